"""What every benchmark shares: contenders alternated run by run, median/min/max, a table, results.json."""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

RESULTS = Path(os.environ.get("BENCH_RESULTS") or Path(__file__).resolve().parent / "results.json")


@dataclass
class Figure:
    benchmark: str
    case: str  # e.g. "simulator, 100 items"
    contender: str
    seconds: list[float] = field(default_factory=list)
    error: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def median(self) -> float | None:
        return statistics.median(self.seconds) if self.seconds else None

    def row(self, unit: float = 1.0, suffix: str = " s", reference: "Figure | None" = None) -> list[str]:
        if self.error:
            return [self.case, self.contender, f"failed: {self.error}", "", "", ""]
        med, lo, hi = self.median, min(self.seconds), max(self.seconds)
        assert med is not None
        ratio = ""
        if reference is not None and reference.median:
            ratio = f"{med / reference.median:.2f}×"
        return [self.case, self.contender, f"{med * unit:.4g}{suffix}", f"{lo * unit:.4g}", f"{hi * unit:.4g}", ratio]


def alternate(contenders: dict[str, Callable[[], float]], runs: int, benchmark: str, case: str) -> list[Figure]:
    """Run each contender once per round, in turn, ``runs`` rounds; a contender that fails is reported, not hidden."""
    figures = {name: Figure(benchmark, case, name) for name in contenders}
    for _ in range(runs):
        for name, run in contenders.items():
            fig = figures[name]
            if fig.error:
                continue
            try:
                fig.seconds.append(run())
            except Exception as exc:  # a benchmark reports a contender that cannot run; it never hides it
                fig.error = f"{type(exc).__name__}: {exc}"[:160]
    return list(figures.values())


def table(title: str, header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = [title, "  " + "  ".join(h.ljust(w) for h, w in zip(header, widths))]
    lines += ["  " + "  ".join(str(c).ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def save(name: str, figures: list[Figure], notes: list[str] | None = None) -> None:
    """Merge this benchmark's figures into bench/results.json (one entry per benchmark, the latest run)."""
    data: dict[str, Any] = {}
    if RESULTS.exists():
        try:
            data = json.loads(RESULTS.read_text())
        except ValueError:
            data = {}
    data[name] = {"when": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": machine(),
                  "figures": [dict(asdict(f), median=f.median) for f in figures], "notes": notes or []}
    RESULTS.write_text(json.dumps(data, indent=2) + "\n")


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
