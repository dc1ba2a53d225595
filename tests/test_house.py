"""The house holds its shape: no import cycle, no module importing a layer above its own (tests/house.py)."""

from tests import house
from tests.conftest import ROOT


def test_no_import_cycle():
    assert house.cycles(house.imports(ROOT)) == []


def test_no_module_imports_a_layer_above_its_own():
    assert [str(a) for a in house.upward(house.imports(ROOT))] == []


def test_every_module_of_the_executive_sits_in_a_layer():
    loose = [m for m in house.modules(ROOT) if house.layer(m) == "executive" and m != "executive"]
    assert loose == [], "a module directly under executive/ belongs in one of the layer folders"


def test_the_map_finds_what_it_is_meant_to(tmp_path):
    """A cycle, an upward import and a simulator that imports protocol code are all seen."""
    for folder in ("executive/mavlink", "executive/tree", "executive/sim", "behaviours"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "__init__.py").write_text("")
    (tmp_path / "executive/__init__.py").write_text("")
    (tmp_path / "executive/mavlink/a.py").write_text("from executive.mavlink import b\nfrom executive.tree import t\n")
    (tmp_path / "executive/mavlink/b.py").write_text("def f():\n    from executive.mavlink.a import x\n")
    (tmp_path / "executive/tree/t.py").write_text("import executive.mavlink.a\n")
    (tmp_path / "executive/sim/s.py").write_text("from executive.mavlink.a import x\n")
    graph = house.imports(tmp_path)
    assert ["executive.mavlink.a", "executive.mavlink.b", "executive.tree.t"] in house.cycles(graph)
    arrows = {(a.importer, a.imported) for a in house.upward(graph)}
    # ``from executive.tree import t`` imports the package executive.tree and its module t: both point up.
    assert arrows == {("executive.mavlink.a", "executive.tree.t"), ("executive.mavlink.a", "executive.tree"),
                      ("executive.sim.s", "executive.mavlink.a")}
