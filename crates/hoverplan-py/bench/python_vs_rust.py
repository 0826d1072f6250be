"""Python against Rust, release builds (docs/performance.md, "Python").

1. One plan: the wall time of ``hp.plan`` (Python call, GIL release, plan.json document,
   arrays) against the library's own time for the same plan (``timings.total``: roadmap through
   verification, what a Rust caller of ``Planner::plan`` pays), and against the CLI's.
2. Batches: ``plan_batch`` queries/s against ``hoverplan plan --queries``'s on the same CSV.

    python bench/python_vs_rust.py HOVERPLAN_BINARY [--runs 20] [--queries 400]
"""

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import hoverplan as hp


def one_plan(binary, name, seed, runs):
    sc = hp.Scenario.load(name)
    hp.plan(sc, seed=seed)  # warm-up
    walls, inner = [], []
    for _ in range(runs):
        t = time.perf_counter()
        p = hp.plan(sc, seed=seed)
        walls.append(time.perf_counter() - t)
        inner.append(p.timings["total"])
    cli = []
    for _ in range(runs):
        r = subprocess.run([binary, "plan", name, "--seed", str(seed)], capture_output=True, text=True)
        cli.append(float(re.search(r"total ([0-9.]+) ms", r.stdout + r.stderr).group(1)) / 1e3)
    w, i, c = statistics.median(walls), statistics.median(inner), statistics.median(cli)
    print(f"{name} seed {seed}: hp.plan wall {w * 1e3:.1f} ms, its library total {i * 1e3:.1f} ms "
          f"(+{(w / i - 1) * 100:.1f} %), CLI total {c * 1e3:.1f} ms (Python wall / CLI: {w / c:.3f}); "
          f"medians of {runs}")


def batch(binary, name, n, threads):
    rng = np.random.default_rng(1)
    sc = hp.Scenario.load(name)
    start = np.column_stack([rng.uniform(1.5, 3, n), rng.uniform(1.5, 3, n), np.full(n, 1.5)])
    goal = np.column_stack([rng.uniform(12, 14.5, n), rng.uniform(1.5, 3, n), np.full(n, 1.5)])
    q = np.hstack([start, goal])
    seeds = np.arange(n) % 4
    with tempfile.TemporaryDirectory() as d:
        csv = Path(d) / "q.csv"
        csv.write_text("sx,sy,sz,gx,gy,gz,seed\n" + "".join(
            ",".join(repr(float(x)) for x in row) + f",{s}\n" for row, s in zip(q, seeds)))
        t = time.perf_counter()
        r = subprocess.run([binary, "plan", name, "--queries", str(csv), "--out", str(Path(d) / "p.jsonl"),
                            "--threads", str(threads)], capture_output=True, text=True)
        cli_wall = time.perf_counter() - t
        m = re.search(r"([0-9]+) of ([0-9]+) queries succeeded.*?([0-9.]+) queries/s", r.stdout + r.stderr)
    t = time.perf_counter()
    b = hp.plan_batch(sc, q, seeds=seeds, threads=threads)
    py_wall = time.perf_counter() - t
    print(f"{name}, {n} queries, {threads} threads: CLI --queries {m.group(3)} queries/s "
          f"({m.group(1)} succeeded; process wall {cli_wall:.2f} s), plan_batch {n / py_wall:.1f} queries/s "
          f"({int(b.ok.sum())} succeeded; wall {py_wall:.2f} s)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--queries", type=int, default=400)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    for name, seed in [("simple", 1), ("maze", 3)]:
        one_plan(a.binary, name, seed, a.runs)
    batch(a.binary, "simple", a.queries, a.threads)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
