#!/usr/bin/env python3
"""Work-precision diagram of settle's integrators against the Boost.Odeint peer (issue 13).

Runs (or reads) the WP/ rows of build/bench/settle_bench_peer: every method and the peer at
rtol 1e-5 ... 1e-11 (atol = rtol / 100) on Case 1 and Case 2, each row's error taken against a
tight settle run (verner56, rtol 1e-12, atol 1e-14). Draws error against wall time, one panel
per case and error measure, and writes the rows as a Markdown table.

    tools/work_precision.py [--json wp.json] [--out docs/work_precision]

Without --json it runs the benchmark (about 10 minutes on the 2-core machine).
"""
import argparse
import json
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = {"paper_case1": "Case 1 (CFFOP-FNITSMC, 12 states)",
         "paper_case2_aso": "Case 2 (NN + ASO, 92 states)"}
MEASURES = {"err_e1": "max |Δe1| at 0.25 … 10 s [rad]", "err_iae": "max relative error of IAE"}
STYLE = {"lean_peer_dp45": ("k", "o", "lean peer: Boost.Odeint dopri5 over its own right-hand side"),
         "peer_dp45": ("0.6", "x", "Boost.Odeint dopri5 over settle's model (not lean)")}
PEERS = ("lean_peer_dp45", "peer_dp45")
# The peer a case's ratios are read against: the lean one where it exists.
def peer_of(rows, case):
    have = {r["method"] for r in rows if r["case"] == case}
    return next((p for p in PEERS if p in have), None)


def run_benchmark(path):
    exe = os.path.join(ROOT, "build", "bench", "settle_bench_peer")
    if not os.path.exists(exe):
        sys.exit(f"work_precision: {exe} is not built (cmake --build build)")
    subprocess.run([exe, "--benchmark_filter=^WP/", f"--benchmark_out={path}",
                    "--benchmark_out_format=json"], check=True, stdout=subprocess.DEVNULL)


def load(path):
    with open(path) as f:
        doc = json.load(f)
    rows = []
    for b in doc["benchmarks"]:
        parts = b["name"].split("/")
        if len(parts) < 4 or parts[0] != "WP" or b.get("error_occurred"):
            continue
        rtol = float(parts[2].replace("rtol", ""))
        scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        rows.append({"case": parts[1], "rtol": rtol, "method": parts[3],
                     "wall": b["real_time"] * scale, "err_e1": b["err_e1"],
                     "err_iae": b["err_iae"], "err_isv": b["err_isv"], "rhs": b["rhs"],
                     "steps": b["steps"]})
    return rows


def draw(rows, out):
    methods = sorted({r["method"] for r in rows}, key=lambda m: (m not in PEERS, m))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(len(MEASURES), len(CASES), figsize=(12, 9), squeeze=False)
    for j, (case, title) in enumerate(CASES.items()):
        for i, (measure, label) in enumerate(MEASURES.items()):
            ax = axes[i][j]
            for k, m in enumerate(methods):
                pts = sorted((r["rtol"], r["wall"], r[measure]) for r in rows
                             if r["case"] == case and r["method"] == m and r[measure] > 0)
                if not pts:
                    continue
                c, mk, name = STYLE.get(m, (colours[k % len(colours)], "s", f"settle {m}"))
                ax.loglog([p[1] for p in pts], [p[2] for p in pts], marker=mk, color=c, label=name,
                          linestyle="--" if m in PEERS else "-")
            ax.set_title(title, fontsize=10)
            ax.set_xlabel("wall time [s]")
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="upper right")  # the slow, inaccurate corner holds no point
    fig.suptitle("Work-precision: error against a tight run (verner56, rtol 1e-12) for rtol 1e-5 … 1e-11",
                 fontsize=11)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{out}.{ext}", dpi=110)
    with open(f"{out}.md", "w") as f:
        f.write(ratio_table(rows))
        f.write("\n| case | method | rtol | wall [s] | rhs | steps | err e1 [rad] | err IAE | err ISV |\n")
        f.write("|---|---|---|---|---|---|---|---|---|\n")
        for r in sorted(rows, key=lambda r: (r["case"], r["method"], -r["rtol"])):
            f.write(f"| {r['case']} | {r['method']} | {r['rtol']:.0e} | {r['wall']:.3f} | {r['rhs']:.0f} | "
                    f"{r['steps']:.0f} | {r['err_e1']:.2e} | {r['err_iae']:.2e} | {r['err_isv']:.2e} |\n")


def peer_time_at(pts, err):
    """The peer's wall time at error `err`, interpolated log-log on its (error, time) points;
    None when err is below the peer's best error (it never gets there)."""
    import math
    pts = sorted(pts)  # by error
    if not pts or err < pts[0][0]:
        return None
    if err >= pts[-1][0]:
        return pts[-1][1]
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e0 <= err <= e1:
            if e1 == e0:
                return min(t0, t1)
            w = (math.log(err) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + w * (math.log(t1) - math.log(t0)))
    return None


def ratio_table(rows):
    """settle against its case's peer at equal accuracy (max |Δe1|): the peer's time at settle's
    error over settle's time (> 1: settle is faster)."""
    out = ["| case | settle method | rtol | its err e1 [rad] | settle wall [s] | peer | peer wall at that error [s] | ratio |",
           "|---|---|---|---|---|---|---|---|"]
    for case in CASES:
        peer = peer_of(rows, case)
        if not peer:
            continue
        # The peer's time to reach an error at most e: its fastest run with an error <= e.
        raw = sorted((r["err_e1"], r["wall"]) for r in rows if r["case"] == case and r["method"] == peer and r["err_e1"] > 0)
        front, best = [], float("inf")
        for e, t in raw:
            if t < best:
                front.append((e, t))
                best = t
        for r in sorted((r for r in rows if r["case"] == case and r["method"] not in PEERS), key=lambda r: (r["method"], -r["rtol"])):
            t = peer_time_at(front, r["err_e1"])
            ratio = f"{t / r['wall']:.2f}x" if t else "beyond the peer's best"
            out.append(f"| {case} | {r['method']} | {r['rtol']:.0e} | {r['err_e1']:.2e} | {r['wall']:.3f} | {peer} | "
                       f"{t:.3f} |  {ratio} |" if t else
                       f"| {case} | {r['method']} | {r['rtol']:.0e} | {r['err_e1']:.2e} | {r['wall']:.3f} | {peer} | – | {ratio} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="a benchmark JSON already written (else the benchmark runs)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "work_precision"))
    a = ap.parse_args()
    path = a.json
    if not path:
        path = a.out + ".json"
        run_benchmark(path)
    rows = load(path)
    if not rows:
        sys.exit(f"work_precision: {path} has no WP/ rows")
    draw(rows, a.out)
    print(f"wrote {a.out}.png, {a.out}.svg, {a.out}.md")


if __name__ == "__main__":
    main()
