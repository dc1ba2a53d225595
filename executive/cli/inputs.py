"""Reading what a command is given: the leaf registry trees are built from, and problems printed as file:line."""

from __future__ import annotations

import sys

from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT
from executive.tree.registry import LeafRegistry


def leaves() -> LeafRegistry:
    """The registry of leaves the loader builds trees from (the CLI is what knows ``behaviours``)."""
    from behaviours import leaf_registry
    return leaf_registry()


def report_problems(problems: Problems) -> int:
    for e in problems.errors:
        print(str(e), file=sys.stderr)
    return EXIT_BAD_INPUT
