"""The YAML loader on generated and mutated trees: a valid tree or a clean validation error, never another
exception (issue 13). A tree that validates and takes no parameters also builds."""

from __future__ import annotations

import math
import random
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from behaviours import leaf_registry
from executive.schema.yaml_source import Problems
from executive.tree.loader.build import build_tree
from executive.tree.loader.node_kinds import NODE_KINDS
from executive.tree.loader.parse import load_tree
from tests.conftest import ROOT

pytestmark = pytest.mark.timeout(300)
REGISTRY = leaf_registry()
LEAVES = sorted(REGISTRY.names())
PORT_NAMES = sorted({p.name for name in LEAVES for p in REGISTRY.ports(name)} | {"name", "memory", "policy",
                                                                               "seconds", "attempts", "synchronise"})

values = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                   st.sampled_from(["$p", "$missing", "all", "one", "on_success", "", "x" * 300]),
                   st.text(max_size=8), st.lists(st.integers(), max_size=3))
params = st.dictionaries(st.sampled_from(PORT_NAMES + ["bogus"]), values, max_size=3)


def _leaf():
    return st.one_of(st.sampled_from(LEAVES + ["NoSuchLeaf"]),
                     st.builds(lambda k, p: {k: p}, st.sampled_from(LEAVES + ["NoSuchLeaf"]), params))


def _valid(port):
    """A value the port takes (most generated nodes should be well-formed, or only errors are tested)."""
    if port.choices:
        return st.sampled_from(port.choices)
    if port.type is bool:
        return st.booleans()
    if port.type is int:
        return st.integers(max(1, int(port.minimum or 1)), 5)
    if port.type is float:
        return st.floats(float(port.minimum or 0.0), 100.0)
    return st.text(min_size=1, max_size=8)


def _kind_params(kind):
    spec = NODE_KINDS[kind]
    required = {p.name: _valid(p) for p in spec.keys if p.required}
    optional = {p.name: _valid(p) for p in spec.keys if not p.required}
    return st.fixed_dictionaries(required, optional=optional)


def _composite(children):
    kinds = sorted(NODE_KINDS)

    def make(kind, p, kids, one):
        body = dict(p)
        spec = NODE_KINDS.get(kind)
        if spec is not None and spec.children == "children":
            body["children"] = kids
        elif spec is not None and spec.children == "child":
            body["child"] = one
        for extra in getattr(spec, "extra_nodes", ()):
            body[extra] = one
        return {kind: body}
    well_formed = st.sampled_from(kinds).flatmap(
        lambda k: st.builds(make, st.just(k), _kind_params(k), st.lists(children, min_size=1, max_size=4), children))
    any_keys = st.builds(make, st.sampled_from(kinds + ["loop"]), params, st.lists(children, max_size=4), children)
    return st.one_of(well_formed, well_formed, any_keys)


trees = st.recursive(_leaf(), _composite, max_leaves=12)
declared = st.dictionaries(st.sampled_from(["p", "q"]), st.one_of(st.none(), st.fixed_dictionaries(
    {}, optional={"default": values, "doc": st.text(max_size=5), "type": st.sampled_from(["float", "int", "bogus"])})),
    max_size=2)


def _check(path: Path) -> None:
    try:
        tree = load_tree(path, REGISTRY)
    except Problems as exc:
        assert exc.errors and all(str(e) for e in exc.errors)
        return
    if not tree.parameters:
        build_tree(tree, {}, REGISTRY)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(root=trees, parameters=declared, extra=st.booleans())
def test_a_generated_tree_loads_or_is_a_clean_error(root, parameters, extra):
    doc: dict = {"root": root}
    if parameters:
        doc["parameters"] = parameters
    if extra:
        doc["description"] = "generated"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "tree.yaml"
        path.write_text(yaml.safe_dump(doc, allow_unicode=True))
        _check(path)


def _mutate(text: bytes, rng: random.Random) -> bytes:
    data = bytearray(text)
    for _ in range(rng.randint(1, 6)):
        op = rng.randrange(5)
        i = rng.randrange(len(data) + 1)
        if op == 0 and data:
            del data[i % len(data)]
        elif op == 1:
            data[i:i] = rng.choice([b":", b"-", b"\n", b"  ", b"{", b"]", b"$", b"&a", b"*a", b"!!python/object", b"\t",
                                    b"\xff", b"\x00", b"nan", b"1e999"])
        elif op == 2 and data:
            data[i % len(data)] = rng.randrange(256)
        elif op == 3:
            del data[i:]
        else:
            lines = bytes(data).split(b"\n")
            rng.shuffle(lines)
            data = bytearray(b"\n".join(lines))
    return bytes(data)


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), which=st.sampled_from(["survey.yaml", "emergency.yaml"]))
def test_a_mutated_real_tree_loads_or_is_a_clean_error(seed, which):
    source = ROOT / "trees" / which
    with tempfile.TemporaryDirectory() as tmp:
        for f in (ROOT / "trees").glob("*.yaml"):
            shutil.copy(f, Path(tmp) / f.name)  # the subtrees a mutated file still names
        path = Path(tmp) / which
        path.write_bytes(_mutate(source.read_bytes(), random.Random(seed)))
        _check(path)


def _loads(root) -> bool:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "tree.yaml"
        path.write_text(yaml.safe_dump({"root": root}))
        try:
            load_tree(path, REGISTRY)
        except Problems:
            return False
    return True


def _size(node) -> int:
    if isinstance(node, dict):
        return 1 + sum(_size(v) for v in node.values())
    if isinstance(node, list):
        return sum(_size(v) for v in node)
    return 1 if isinstance(node, str) and node in LEAVES else 0


def test_the_generator_makes_valid_trees_too():
    # A property that only ever saw errors would prove little: hypothesis must find a valid tree of some size.
    from hypothesis import find
    found = find(trees, lambda t: _size(t) >= 4 and _loads(t), settings=settings(max_examples=2000, database=None))
    assert _loads(found) and math.isfinite(_size(found))
