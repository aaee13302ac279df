"""aerobat.design — see DESIGN.md; not yet implemented (later issues)."""
