"""Loading and validating trees, then building py_trees trees.

Validation is complete before anything is built or connected: every problem
found is reported at once, each as ``file:line:col: message``.

A **tree file** has ``root`` (one node) and optional ``parameters`` (what the
tree takes from a mission or a parent tree) and ``description``. A parameter
that does not say its type or default takes them from the ports it feeds:
each default lives in one place, the leaf's port. A **mission file** (which
names a tree file) is loaded by :mod:`executive.flight.mission_file`.
See docs/mission-files.md for the full schema.

Leaves come from a :class:`~executive.tree.registry.LeafRegistry` the caller
gives; the other node kinds are the table :data:`NODE_KINDS`, each with its
own builder.
"""
