"""The behaviour tree: blackboard keys, the leaf registry, the YAML loader, and the runner that ticks it."""
