#!/usr/bin/python3
"""The paper's figures, redrawn from the runs of `settle reproduce`.

    tools/reproduce_figs.py MANIFEST.json OUTDIR

MANIFEST.json is written by `settle reproduce`: one entry per experiment with its group
(fig3, fig4, case1, case2), label (law or controller), mode, the run file (relative to the
manifest's directory) and its indices. Writes, as PNG and SVG, into OUTDIR:
  fig3   approach laws, Delta = 0: s(t) and |s(t)| (log) of CFFOP and the five standard laws
  fig4   the same under Delta(t) = 5 sin t + 0.5 sin(200 pi t), |u| <= 30: s, a zoom, u
  fig6   Case 1 joint positions q against q_r (three controllers)
  fig7   Case 1 tracking errors e1 (linear and log |e1|)
  fig8   Case 1 applied torques tau_m
  fig9   Case 1 indices IAE, ITAE, ISV(tau_m) summed over the joints, per controller and mode
  fig10  Case 2 positions, with the ASO (eq 49) and without (eq 50)
  fig11  Case 2 velocities
  fig12  Case 2 position errors e1
  fig13  Case 2 velocity errors e1'
  fig14  Case 2 commanded and applied torques
  fig15  Case 2 sliding variables s
  fig16  Case 2 indices
  modes_case1, modes_case2  |e1(1 ms run) - e1(continuous)| of the proposed controller
A figure whose runs are all missing (or stopped before t_final) is left out. Prints one line
"wrote PATH" per file.
Errors are one line "reproduce_figs.py: ..." and exit 2.
"""
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PROG = "reproduce_figs.py"
LAWS = ["cffop", "exponential", "power_rate", "fast_power", "double_power", "super_twisting"]
LAW_NAMES = {"cffop": "CFFOP (eq 44)", "exponential": "exponential", "power_rate": "power-rate",
             "fast_power": "fast power", "double_power": "double power", "super_twisting": "super-twisting"}
CASE1 = ["cffop_fnitsmc", "afnitsmc", "anftsmc"]
CASE2 = ["cffop_fnitsmc_nn_aso", "cffop_fnitsmc_nn"]
NAMES = {"cffop_fnitsmc": "CFFOP-FNITSMC (eq 48)", "afnitsmc": "AFNITSMC", "anftsmc": "ANFTSMC",
         "cffop_fnitsmc_nn_aso": "with ASO (eq 49)", "cffop_fnitsmc_nn": "without ASO (eq 50)"}
MODES = ["continuous", "sampled", "rk4"]


def die(msg):
    print(f"{PROG}: {msg}", file=sys.stderr)
    sys.exit(2)


class Run:
    """The uniform output rows of one run file (event rows left out: strictly increasing t)."""

    def __init__(self, path):
        self.f = h5py.File(path, "r")
        kind = self.f["row_kind"][:] if "row_kind" in self.f else None
        t = np.asarray(self.f["time"][:], dtype=float)
        keep = np.ones(len(t), bool) if kind is None else np.isin(kind, (0, 3, 4))
        # one row per time (start/end rows can repeat an output time)
        idx = np.nonzero(keep)[0]
        _, first = np.unique(t[idx], return_index=True)
        self.rows = idx[np.sort(first)]
        self.t = t[self.rows]

    def get(self, name):
        for g in ("states", "signals"):
            if g in self.f and name in self.f[g]:
                a = np.asarray(self.f[g][name][:], dtype=float)
                a = a.reshape(a.shape[0], -1)
                return a[self.rows]
        return None


def main():
    if len(sys.argv) != 3:
        die("usage: reproduce_figs.py MANIFEST.json OUTDIR")
    try:
        with open(sys.argv[1]) as fh:
            man = json.load(fh)
    except (OSError, ValueError) as e:
        die(f"{sys.argv[1]}: {e}")
    base = os.path.dirname(os.path.abspath(sys.argv[1]))
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    exps = man.get("experiments", [])
    cache = {}

    def entry(group, label, mode="continuous"):
        for e in exps:
            # only runs that reached t_final: a run that stopped early covers a shorter horizon
            if (e.get("group") == group and e.get("label") == label and e.get("mode") == mode
                    and e.get("ran") and e.get("complete", True)):
                return e
        return None

    def run(group, label, mode="continuous"):
        e = entry(group, label, mode)
        if e is None:
            return None
        p = os.path.join(base, e["run"])
        if p not in cache:
            try:
                cache[p] = Run(p)
            except (OSError, KeyError) as err:
                print(f"{PROG}: warning: {p}: {err}", file=sys.stderr)
                cache[p] = None
        return cache[p]

    def save(fig, name):
        for ext in ("png", "svg"):
            final = os.path.join(out, f"{name}.{ext}")
            tmp = os.path.join(out, f".{name}.tmp.{ext}")
            fig.savefig(tmp, dpi=110, bbox_inches="tight")
            os.replace(tmp, final)
            print(f"wrote {final}")
        plt.close(fig)

    quick = " (--quick: arm runs to 2 s)" if man.get("quick") else ""

    # --- Figures 3 and 4 -------------------------------------------------------------------
    for fig_id, title in (("fig3", "Figure 3: approach laws, Δ = 0"),
                          ("fig4", "Figure 4: approach laws under Δ(t) = 5 sin t + 0.5 sin 200πt, |u| ≤ 30")):
        runs = [(law, run(fig_id, law)) for law in LAWS]
        runs = [(l, r) for l, r in runs if r is not None and r.get("s") is not None]
        if not runs:
            continue
        n = 2 if fig_id == "fig3" else 3
        fig, ax = plt.subplots(n, 1, figsize=(8, 3 * n), sharex=True)
        for law, r in runs:
            s = r.get("s")[:, 0]
            ax[0].plot(r.t, s, label=LAW_NAMES[law])
            if fig_id == "fig3":
                ax[1].semilogy(r.t, np.maximum(np.abs(s), 1e-18), label=LAW_NAMES[law])
            else:
                ax[1].plot(r.t, s)
                u = r.get("u")
                if u is not None:
                    ax[2].plot(r.t, u[:, 0])
            e = entry(fig_id, law)
            tr = e.get("t_reach") if e else None
            if tr is not None:
                ax[0].plot([tr], [0.0], "o", ms=4, color=ax[0].lines[-1].get_color())
        ax[0].set_ylabel("s")
        ax[0].legend(fontsize=8)
        ax[0].set_title(title + " (dots: s reaches 0, located)")
        if fig_id == "fig3":
            ax[1].set_ylabel("|s| (floor 1e-18)")
        else:
            ax[1].set_ylim(-0.02, 0.02)
            ax[1].set_ylabel("s (zoom)")
            ax[2].set_ylabel("applied u")
        ax[-1].set_xlabel("t [s]")
        save(fig, fig_id)

    # --- time plots of the arm ---------------------------------------------------------------
    def joint_plot(name, group, labels, title, panels, ylabels, log_second=False):
        runs = [(l, run(group, l)) for l in labels]
        runs = [(l, r) for l, r in runs if r is not None]
        if not runs:
            return
        rowsn = 2 if log_second else 1
        fig, ax = plt.subplots(rowsn, 2, figsize=(11, 3.4 * rowsn), squeeze=False, sharex=True)
        for j in range(2):
            for spec in panels:
                ref = spec.get("ref")
                if ref:
                    r0 = runs[0][1]
                    v = r0.get(ref)
                    if v is not None:
                        ax[0][j].plot(r0.t, v[:, j], "k--", lw=1, label=spec.get("ref_label", ref))
            for l, r in runs:
                for spec in panels:
                    v = r.get(spec["signal"])
                    if v is None:
                        continue
                    lab = NAMES[l] + spec.get("suffix", "")
                    line = ax[0][j].plot(r.t, v[:, j], lw=1, ls=spec.get("ls", "-"), label=lab)
                    if log_second:
                        ax[1][j].semilogy(r.t, np.maximum(np.abs(v[:, j]), 1e-16), lw=1, color=line[0].get_color())
            ax[0][j].set_title(f"joint {j + 1}")
            ax[0][j].set_ylabel(ylabels[0])
            if log_second:
                ax[1][j].set_ylabel(ylabels[1])
            ax[-1][j].set_xlabel("t [s]")
        ax[0][0].legend(fontsize=8)
        fig.suptitle(title + quick)
        save(fig, name)

    joint_plot("fig6", "case1", CASE1, "Figure 6: Case 1 joint positions", [{"signal": "q", "ref": "q_r", "ref_label": "q_r (eq 46)"}], ["q [rad]"])
    joint_plot("fig7", "case1", CASE1, "Figure 7: Case 1 tracking errors", [{"signal": "e1"}], ["e1 [rad]", "|e1| [rad]"], log_second=True)
    joint_plot("fig8", "case1", CASE1, "Figure 8: Case 1 applied torques", [{"signal": "tau_m"}], ["τ_m [N m]"])
    joint_plot("fig10", "case2", CASE2, "Figure 10: Case 2 joint positions", [{"signal": "q", "ref": "q_r", "ref_label": "q_r (eq 46)"}], ["q [rad]"])
    joint_plot("fig11", "case2", CASE2, "Figure 11: Case 2 joint velocities", [{"signal": "qd", "ref": "q_r_dot", "ref_label": "q_r'"}], ["q' [rad/s]"])
    joint_plot("fig12", "case2", CASE2, "Figure 12: Case 2 position errors", [{"signal": "e1"}], ["e1 [rad]", "|e1| [rad]"], log_second=True)
    joint_plot("fig13", "case2", CASE2, "Figure 13: Case 2 velocity errors", [{"signal": "e1_dot"}], ["e1' [rad/s]", "|e1'| [rad/s]"], log_second=True)
    joint_plot("fig14", "case2", CASE2, "Figure 14: Case 2 control torques (solid τ_c, dotted τ_m)",
               [{"signal": "tau_c"}, {"signal": "tau_m", "ls": ":", "suffix": " τ_m"}], ["τ [N m]"])
    joint_plot("fig15", "case2", CASE2, "Figure 15: Case 2 sliding variables", [{"signal": "s"}], ["s", "|s|"], log_second=True)

    # --- Figures 9 and 16: the indices ---------------------------------------------------------
    def bars(name, group, labels, title):
        parts = [("iae", "IAE [rad s]"), ("itae", "ITAE [rad s²]"), ("isv_tau_m", "ISV(τ_m) [N² m² s]")]
        have = [(l, m, entry(group, l, m)) for l in labels for m in MODES]
        if not any(e for _, _, e in have):
            return
        fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
        width = 0.8 / len(MODES)
        for k, (key, ylabel) in enumerate(parts):
            for mi, m in enumerate(MODES):
                vals = []
                for l in labels:
                    e = entry(group, l, m)
                    vals.append(sum(e[key]) if e and e.get(key) else np.nan)
                x = np.arange(len(labels)) + (mi - (len(MODES) - 1) / 2) * width
                ax[k].bar(x, vals, width, label=m + (" (1 ms)" if m != "continuous" else ""))
            ax[k].set_xticks(np.arange(len(labels)))
            ax[k].set_xticklabels([NAMES[l] for l in labels], rotation=15, fontsize=8)
            ax[k].set_title(ylabel + ", summed over the joints", fontsize=9)
        ax[0].legend(fontsize=8)
        fig.suptitle(title + quick)
        save(fig, name)

    bars("fig9", "case1", CASE1, "Figure 9: Case 1 indices")
    bars("fig16", "case2", CASE2, "Figure 16: Case 2 indices")

    # --- 1 ms settings against the error-controlled run ----------------------------------------
    for name, group, label in (("modes_case1", "case1", "cffop_fnitsmc"), ("modes_case2", "case2", "cffop_fnitsmc_nn_aso")):
        ref = run(group, label)
        if ref is None or ref.get("e1") is None:
            continue
        fig, ax = plt.subplots(1, 2, figsize=(11, 3.4), sharey=True)
        drawn = False
        for m in ("sampled", "rk4"):
            r = run(group, label, m)
            if r is None or r.get("e1") is None:
                continue
            for j in range(2):
                d = np.abs(np.interp(ref.t, r.t, r.get("e1")[:, j]) - ref.get("e1")[:, j])
                ax[j].semilogy(ref.t, np.maximum(d, 1e-16), lw=1, label=f"{m} 1 ms")
                drawn = True
        if not drawn:
            plt.close(fig)
            continue
        for j in range(2):
            ax[j].set_title(f"joint {j + 1}")
            ax[j].set_xlabel("t [s]")
        ax[0].set_ylabel("|e1(1 ms) − e1(continuous)| [rad]")
        ax[0].legend(fontsize=8)
        fig.suptitle(f"{NAMES[label]}: the paper's 1 ms setting against the error-controlled run" + quick)
        save(fig, name)


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except Exception as err:  # one line, whatever went wrong
        die(f"{type(err).__name__}: {err}")
