"""The exit codes of the ``aerobat`` command: 0 success, 1 a stage failed (missing or
corrupt artefact; ``aerobat replay``: also the replayed thrusts diverged from the logged
ones), 2 bad input (an invalid configuration, scenario, spec, log file or argument)."""

from __future__ import annotations

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
