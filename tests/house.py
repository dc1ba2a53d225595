"""The import map of executive/ and behaviours/: cycles, imports of a layer above, and the longest modules.

Every import counts, at the top, inside functions and under TYPE_CHECKING (a cycle there is still a cycle a
reader must hold in their head). Run it: ``python -m tests.house [ROOT]``; ``tests/test_house.py`` holds the
code to no cycle and no upward import.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

# The layers, lowest first: a module may import its own layer and those below it, never one above. The data's way
# through them: link (mavlink) -> telemetry snapshot -> leaves (behaviours) -> vehicle -> commands and transfers
# (mavlink) -> link.
LAYERS = ("schema", "mavlink", "autopilots", "mission", "vehicle", "tree", "behaviours", "sdk", "review", "api",
          "flight", "fleet", "sitl", "campaign", "cli")
# flight assembles one flight from all below it (executive.flight.flight.Flight); the campaign and the CLI fly it.
# The simulator is an autopilot of its own: it shares no protocol code with the executive, so it may import only
# the schema layer (its options are ports and its time the schema's clock), and only the CLI and a campaign (whose
# stepped flights run it in their own thread) start it; a fleet's simulated vehicles and the SITL harness read its
# fault specs (KIND:VALUE[@T]), which both pass on.
SIM = "sim"
SIM_MAY_IMPORT = ("schema",)
MAY_IMPORT_SIM = ("fleet", "sitl", "campaign", "cli")
LONG_LINES = 400


@dataclass(frozen=True)
class Arrow:
    importer: str
    imported: str
    line: int

    def __str__(self) -> str:
        return f"{self.importer} -> {self.imported} (line {self.line})"


def modules(root: Path) -> dict[str, Path]:
    out = {}
    for pkg in ("executive", "behaviours"):
        for path in sorted((root / pkg).rglob("*.py")):
            name = ".".join(path.relative_to(root).with_suffix("").parts)
            out[name.removesuffix(".__init__")] = path
    return out


def imports(root: Path) -> dict[str, list[tuple[str, int]]]:
    """Each module's imports of other modules of the project, with the line."""
    mods = modules(root)

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    out: dict[str, list[tuple[str, int]]] = {}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        found: dict[str, int] = {}
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(parts + ([base] if base else []))
                names = [f"{base}.{a.name}" for a in node.names] + [base]
            for name in names:
                target = resolve(name)
                if target is not None and target != mod:
                    found.setdefault(target, node.lineno)
        out[mod] = sorted(found.items())
    return out


def layer(mod: str) -> str:
    parts = mod.split(".")
    if parts[0] == "behaviours":
        return "behaviours"
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS + (SIM,)) else "executive"


def cycles(graph: dict[str, list[tuple[str, int]]]) -> list[list[str]]:
    """Strongly connected groups of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w, _ in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))
    for v in graph:
        if v not in index:
            visit(v)
    return sorted(groups)


def upward(graph: dict[str, list[tuple[str, int]]]) -> list[Arrow]:
    """Imports of a layer above the importer's, and the simulator's imports across its border."""
    rank = {name: i for i, name in enumerate(LAYERS)}
    out = []
    for mod, targets in graph.items():
        mine = layer(mod)
        for target, line in targets:
            theirs = layer(target)
            if mine == theirs or (theirs == "executive" and target == "executive"):
                continue
            if mine == SIM:
                bad = theirs not in SIM_MAY_IMPORT
            elif theirs == SIM:
                bad = mine not in MAY_IMPORT_SIM
            elif mine in rank and theirs in rank:
                bad = rank[theirs] > rank[mine]
            else:  # a module outside every layer (executive/*.py) is a layer of its own: flagged both ways
                bad = True
            if bad:
                out.append(Arrow(mod, target, line))
    return out


def long_modules(root: Path, limit: int = LONG_LINES) -> list[tuple[str, int]]:
    sizes = [(mod, sum(1 for _ in path.open(encoding="utf-8"))) for mod, path in modules(root).items()]
    return sorted(((m, n) for m, n in sizes if n > limit), key=lambda mn: -mn[1])


def main(argv: list[str]) -> int:
    root = Path(argv[0]) if argv else Path(__file__).resolve().parents[1]
    graph = imports(root)
    found_cycles, arrows = cycles(graph), upward(graph)
    print(f"{len(graph)} modules, {sum(len(t) for t in graph.values())} imports between them; layers, lowest first: "
          f"{' < '.join(LAYERS)}; {SIM} imports only {', '.join(SIM_MAY_IMPORT)}")
    for group in found_cycles:
        print("cycle:", " <-> ".join(group))
    for arrow in arrows:
        print("upward:", arrow)
    for mod, n in long_modules(root):
        print(f"over {LONG_LINES} lines: {mod} {n}")
    print(f"cycles: {len(found_cycles)}; upward imports: {len(arrows)}; modules over {LONG_LINES} lines: "
          f"{len(long_modules(root))}")
    return 1 if found_cycles or arrows else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
