#!/usr/bin/env python3
"""Where the time goes, per world, from a `hoverplan bench --out bench.json` file.

  python3 benchmarks/worlds/diagnose.py bench.json

Per scenario, medians over its runs (ms): total, the roadmap (build + query), refine, nlp and
its qp / eval / hessian shares, nlp per iteration, verify; iterations (summed over attempts),
the solver statuses, the refined path's segments and length, its mean speed (length / tf) and
the smallest flown clearance less d_min (m).
"""
import json
import statistics
import sys
from collections import Counter, defaultdict


def main(path):
    runs = json.load(open(path))["runs"]
    by = defaultdict(list)
    for r in runs:
        by[r["scenario"]["name"]].append(r)
    cols = ["total", "rm+q", "refine", "nlp", "qp", "eval", "hess", "nlp/it", "verify", "iters", "segs", "len m",
            "v m/s", "clr-d"]
    w = max(len(n) for n in by)
    print(f"{'scenario':<{w}} " + " ".join(f"{c:>7}" for c in cols) + "  statuses")
    for name in sorted(by):
        rs = by[name]
        med = lambda f: statistics.median(f(r) for r in rs)
        ms = lambda k: med(lambda r: 1e3 * r["timings_s"][k])
        iters = lambda r: sum(a["iterations"] for a in r["solver"]["attempts"])
        length = lambda r: sum(
            sum((a - b) ** 2 for a, b in zip(p, q)) ** 0.5 for p, q in zip(r["refined_path"], r["refined_path"][1:]))
        solved = [r for r in rs if r["solver"]["attempts"]]
        per_it = statistics.median(
            1e3 * r["timings_s"]["nlp"] / max(1, iters(r)) for r in solved) if solved else float("nan")
        clr = [r["verification"]["min_clearance"] - r["scenario"]["d_min"] for r in rs if r.get("verification")]
        vals = [ms("total"), med(lambda r: 1e3 * (r["timings_s"]["roadmap"] + r["timings_s"]["query"])),
                ms("refine"), ms("nlp"), med(lambda r: 1e3 * r["solver"].get("qp_s", 0)),
                med(lambda r: 1e3 * r["solver"].get("eval_s", 0)), med(lambda r: 1e3 * r["solver"].get("hessian_s", 0)),
                per_it, ms("verify"), med(iters), med(lambda r: max(0, len(r["refined_path"]) - 1)), med(length),
                med(lambda r: length(r) / r["scenario"]["final_time"]), min(clr) if clr else float("nan")]
        st = Counter(f"{a['solver_status']}" for r in rs for a in r["solver"]["attempts"]) + Counter(
            r["status"] for r in rs if not r["solver"]["attempts"])
        print(f"{name:<{w}} " + " ".join(f"{v:>7.1f}" if abs(v) >= 1 or v != v else f"{v:>7.3f}" for v in vals)
              + "  " + ", ".join(f"{k} {n}" for k, n in sorted(st.items())))


if __name__ == "__main__":
    main(sys.argv[1])
