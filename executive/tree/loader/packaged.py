"""The missions and trees bt-exec ships: README's ``missions/survey.yaml`` flies from an installed wheel too.

``executive/flights/`` holds ``missions/`` and ``trees/`` laid out as the checkout's top level has them (there they
are links to the top-level folders; a wheel has copies, its package data), so a mission's ``tree:
../trees/survey.yaml`` and ``pois: {file: path.poi}`` resolve the same in both. A mission or tree named on the
command line that is no file here is looked for among them: ``survey``, ``survey.yaml``, ``missions/survey.yaml``
or ``trees/survey.yaml``. A file here always wins.
"""

from __future__ import annotations

from pathlib import Path

FLIGHTS = Path(__file__).resolve().parent.parent.parent / "flights"
FOLDERS = ("missions", "trees")
SUFFIXES = (".yaml", ".yml")


def packaged(given: Path | str) -> Path | None:
    """The packaged mission or tree that ``given`` names, where ``given`` is no file; None otherwise."""
    path = Path(given)
    if path.exists() or path.is_absolute() or path.suffix.lower() not in SUFFIXES + ("",):
        return None
    parts = path.parts
    if len(parts) == 1:
        folders = FOLDERS[:1]  # a bare name is a mission's
    elif len(parts) == 2 and parts[0] in FOLDERS:
        folders = (parts[0],)
    else:
        return None
    names = [path.name] if path.suffix else [path.name + s for s in SUFFIXES]
    for folder in folders:
        for name in names:
            candidate = FLIGHTS / folder / name
            if candidate.is_file():
                return candidate.resolve()
    return None


def packaged_names() -> list[str]:
    """The packaged missions' names (``bt-exec check survey``)."""
    return sorted(p.stem for p in (FLIGHTS / "missions").glob("*.y*ml"))
