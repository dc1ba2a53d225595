"""Reading what a command is given: the leaf registry trees are built from, and problems printed as file:line."""

from __future__ import annotations

import sys

from executive.flight.leaves import leaves as leaves  # where every command finds them
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT


def report_problems(problems: Problems) -> int:
    for e in problems.errors:
        print(str(e), file=sys.stderr)
    return EXIT_BAD_INPUT
