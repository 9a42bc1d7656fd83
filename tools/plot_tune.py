#!/usr/bin/python3
"""Figure of one settle tuning record (tune.h5 written by `settle tune`).

    tools/plot_tune.py TUNE.h5 STEM

Writes STEM.png and STEM.svg:
  a run        the objective of every evaluation (failed ones as crosses at the penalty,
               infeasible ones hollow) and the best feasible objective so far, against the
               evaluation number, one colour per phase (main, polish)
  --pareto     the front: for each weight point, the normalised IAE (+ ITAE) and ISV parts
               of its best feasible evaluation, with the training mean at the start at (1, 1)
Prints one line per file written; errors are one line on stderr and exit 1.
"""
import sys

import numpy as np

from atomic_files import save_figure
from tune_record import open_record, text


def die(msg):
    print(f"plot_tune.py: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        die("usage: plot_tune.py TUNE.h5 STEM")
    path, stem = sys.argv[1], sys.argv[2]
    try:
        import h5py  # noqa: F401 (tune_record uses it)
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        die(f"needs h5py and matplotlib ({e})")
    with open_record(path, die) as f:
        ev = f["evaluations"]
        obj = ev["objective"][:]
        status = ev["status"][:]
        phase = ev["phase"][:]
        cons = ev["constraints"][:]
        raw = ev["raw"][:]
        parts = [text(p) for p in f["objective/parts"][:]]
        start = f["objective/start_raw"][:]
        lam = f["phases/lambda"][:]
        ids = f["phases/phase"][:]
        algs = [text(a) for a in f["phases/algorithm"][:]]
        name = text(f.attrs.get("tuning_name", ""))
    n = len(obj)
    if n == 0:
        die(f"{path}: no evaluations")
    feasible = (status == 0) & (np.all(cons <= 1e-6, axis=1) if cons.size else True)
    pareto = len(ids) > 0 and ids.min() >= 2
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    if not pareto:
        k = np.arange(1, n + 1)
        colours = {0: "tab:blue", 1: "tab:orange"}
        for p in sorted(set(phase.tolist())):
            m = phase == p
            label = next((a for i, a in zip(ids, algs) if i == p), f"phase {p}")
            c = colours.get(p, "tab:green")
            ok = m & feasible
            ax.scatter(k[ok], obj[ok], s=9, color=c, label=f"{label}: evaluations")
            bad = m & (status == 0) & ~feasible
            if bad.any():
                ax.scatter(k[bad], obj[bad], s=12, facecolors="none", edgecolors=c, label=f"{label}: infeasible")
            fail = m & (status == 1)
            if fail.any():
                ax.scatter(k[fail], obj[fail], s=16, marker="x", color="tab:red", label="failed (penalty)")
            sus = m & (status == 2)
            if sus.any():
                ax.scatter(k[sus], obj[sus], s=16, marker="+", color="tab:purple", label="suspect run (never the best)")
        best = np.minimum.accumulate(np.where(feasible, obj, np.inf))
        ax.step(k, best, where="post", color="black", lw=1.2, label="best feasible so far")
        finite = obj[feasible]
        if finite.size:
            lo, hi = finite.min(), np.percentile(finite, 95)
            ax.set_ylim(lo - 0.05 * (hi - lo + 1e-12), hi + 0.1 * (hi - lo + 1e-12))
        ax.set_xlabel("evaluation")
        ax.set_ylabel("objective (normalised; the start is the sum of the weights)")
        ax.set_title(f"settle tune {name}: convergence")
    else:
        S, P = start.shape
        isv = np.array([p.startswith("isv") for p in parts])
        xs, ys, ls = [], [], []
        for p, l in zip(ids, lam):
            m = (phase == p) & feasible
            if not m.any():
                continue
            i = np.where(m)[0][np.argmin(obj[m])]
            norm = raw[i] / start  # cases x parts
            xs.append(norm[:, ~isv].sum(axis=1).mean() / max(1, (~isv).sum()))
            ys.append(norm[:, isv].sum(axis=1).mean() / max(1, isv.sum()))
            ls.append(l)
        ax.plot(xs, ys, "o-", color="tab:blue", label="best of each weight point")
        for x, y, l in zip(xs, ys, ls):
            ax.annotate(f"λ={l:.2f}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.plot([1], [1], "k*", ms=10, label="start")
        ax.set_xlabel("IAE / ITAE part (mean over cases, / start)")
        ax.set_ylabel("ISV part (mean over cases, / start)")
        ax.set_title(f"settle tune {name}: IAE–ISV front (λ = ISV share of the weights)")
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, stem, die)


if __name__ == "__main__":
    main()
