"""aerobat.codegen — see DESIGN.md; not yet implemented (later issues)."""
