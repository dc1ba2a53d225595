"""Reading what a command is given: the leaf registry trees are built from, and problems printed as file:line."""

from __future__ import annotations

import sys

from executive.schema.yaml_source import Problems, SchemaError
from executive.tree.outcome import EXIT_BAD_INPUT
from executive.tree.plugins import PluginError, register_entry_points
from executive.tree.registry import LeafRegistry


def leaves() -> LeafRegistry:
    """The registry of leaves the loader builds trees from (the CLI is what knows ``behaviours``): ours, and
    every installed package's (entry points ``bt_exec.leaves``). Problems (exit 2) for a plugin that cannot
    be taken."""
    from behaviours import leaf_registry
    registry = leaf_registry()
    try:
        register_entry_points(registry)
    except PluginError as exc:
        raise Problems([SchemaError("bt-exec plugin", str(exc))]) from None
    return registry


def report_problems(problems: Problems) -> int:
    for e in problems.errors:
        print(str(e), file=sys.stderr)
    return EXIT_BAD_INPUT
