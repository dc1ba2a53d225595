"""The leaves a flight's tree is built from: bt-exec's own and every installed plugin's."""

from __future__ import annotations

from executive.schema.yaml_source import Problems, SchemaError
from executive.tree.plugins import PluginError, register_entry_points
from executive.tree.registry import LeafRegistry


def leaves() -> LeafRegistry:
    """The registry of leaves the loader builds trees from: ours, and every installed package's (entry points
    ``bt_exec.leaves``). Problems (exit 2) for a plugin that cannot be taken."""
    from behaviours import leaf_registry
    registry = leaf_registry()
    try:
        register_entry_points(registry)
    except PluginError as exc:
        raise Problems([SchemaError("bt-exec plugin", str(exc))]) from None
    return registry
