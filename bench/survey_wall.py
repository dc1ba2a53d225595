"""Wall time of the flagship survey (~1 km) against the built-in simulator at speedup 20.

Goal: under 15 s on a 2-core machine.

    python bench/survey_wall.py [RUNS]
"""

import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(runs: int = 3) -> None:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                              "--sim", "--speedup", "20", "--json", "-q"], capture_output=True, text=True, cwd=ROOT)
        times.append(time.perf_counter() - t0)
        summary = json.loads(out.stdout.strip().splitlines()[-1])
        assert summary["result"] == "completed", summary
    print(f"survey at speedup 20: median {statistics.median(times):.1f} s wall over {runs} runs "
          f"(min {min(times):.1f}, max {max(times):.1f}); upload {summary['upload_s']:.3f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
