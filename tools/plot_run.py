#!/usr/bin/python3
"""Figures of one settle run (an HDF5 file written by `settle simulate -o`).

    tools/plot_run.py RUN.h5 OUTDIR

Writes, as PNG and SVG, every figure the run has data for:
  tracking    e1 and s per joint
  torque      commanded tau_c and applied tau_m per joint, with the +-tau_max limits
  aso         ||zeta|| against the zeta0 ball, and whether the compensator is active
  network     the ARBFNN widths b-hat and outputs Phi, and F_d against the estimate F-hat
  lyapunov    V1 with the Theorem 1 bound curve (MODEL.md §11)
Located events are marked on every time axis. Prints one line per figure written.
"""
import os
import sys
import tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

EVENT_COLOURS = {"sat_upper": "tab:red", "sat_lower": "tab:red", "xi": "tab:purple",
                 "theta1": "tab:green", "theta2": "tab:olive", "aso_ball": "tab:brown"}


def die(msg):
    print(f"plot_run.py: {msg}", file=sys.stderr)
    sys.exit(2)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


class Run:
    def __init__(self, path):
        try:
            self.f = h5py.File(path, "r")
        except OSError as e:
            die(f"{path}: cannot open ({e})")
        if text(self.f.attrs.get("format", "")) != "settle-run":
            die(f"{path}: not a settle run file (no format = settle-run attribute)")
        self.t = self.f["time"][:]
        self.kind = self.f["row_kind"][:]
        self.scenario = tomllib.loads(text(self.f.attrs["scenario_toml"]))
        self.name = text(self.f.attrs.get("scenario_name", os.path.basename(path)))
        ev = self.f["events"]
        self.events = [(float(t), text(k), int(c)) for t, k, c, loc in
                       zip(ev["time"][:], ev["kind"][:], ev["component"][:], ev["located"][:]) if loc]

    def has(self, name):
        return name in self.f["signals"] or name in self.f["states"]

    def get(self, name):
        group = "signals" if name in self.f["signals"] else "states"
        return self.f[group][name][:]


def mark_events(ax, run, joint=None):
    """Thin vertical lines at located events (of this joint, or of no joint)."""
    seen = set()
    for t, kind, comp in run.events:
        if joint is not None and comp not in (-1, joint):
            continue
        colour = EVENT_COLOURS.get(kind, "0.6")
        label = f"event: {kind}" if kind not in seen else None
        seen.add(kind)
        ax.axvline(t, color=colour, lw=0.6, alpha=0.5, label=label)


def finish(fig, axes, run, title, outdir, stem):
    for ax in axes:
        if ax.get_subplotspec().is_last_row():
            ax.set_xlabel("time t [s]")
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    fig.suptitle(f"{run.name}: {title}")
    fig.tight_layout()
    for ext in ("png", "svg"):
        path = os.path.join(outdir, f"{stem}.{ext}")
        fig.savefig(path, dpi=130)
        print(f"wrote {path}")
    plt.close(fig)


def tracking(run, outdir):
    e1 = run.get("e1")
    n = e1.shape[1]
    panels = [("e1", "tracking error e1 [rad]")] + ([("s", "FNITSM surface s [rad/s]")] if run.has("s") else [])
    fig, axes = plt.subplots(len(panels), n, sharex=True, figsize=(5.5 * n, 3.0 * len(panels)), squeeze=False)
    for r, (name, label) in enumerate(panels):
        data = run.get(name)
        for j in range(n):
            ax = axes[r][j]
            ax.plot(run.t, data[:, j], lw=0.9, label=f"{name}, joint {j + 1}")
            mark_events(ax, run, j)
            ax.set_ylabel(label)
    finish(fig, list(axes.flat), run, "tracking", outdir, "tracking")


def torque(run, outdir):
    tc, tm = run.get("tau_c"), run.get("tau_m")
    n = tc.shape[1]
    tau_max = run.scenario["plant"]["tau_max"]
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(9, 3.0 * n), squeeze=False)
    for j in range(n):
        ax = axes[j][0]
        ax.plot(run.t, tc[:, j], lw=0.8, color="0.5", label="commanded tau_c")
        ax.plot(run.t, tm[:, j], lw=1.0, color="tab:blue", label="applied tau_m")
        for s in (1, -1):
            ax.axhline(s * tau_max[j], color="tab:red", ls="--", lw=0.8,
                       label="limit +-tau_max" if s == 1 else None)
        # Always show the limits; clip the commanded torque's excursions at 3 tau_max.
        lim = 3 * tau_max[j]
        lo = max(-lim, min(-1.1 * tau_max[j], tc[:, j].min() * 1.05))
        hi = min(lim, max(1.1 * tau_max[j], tc[:, j].max() * 1.05))
        ax.set_ylim(lo, hi)
        ax.set_ylabel(f"joint {j + 1} torque [N m]")
        mark_events(ax, run, j)
    finish(fig, [a[0] for a in axes], run, "torque (tau_c clipped to 3 tau_max in view)", outdir, "torque")


def aso(run, outdir):
    z = run.get("zeta")
    zeta0 = run.scenario["controller"]["aso"]["zeta0"]
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 5.5))
    axes[0].plot(run.t, np.linalg.norm(z, axis=1), label="||zeta||")
    axes[0].axhline(zeta0, color="tab:red", ls="--", label="ball radius zeta0")
    axes[0].set_ylabel("||zeta|| [-]")
    axes[1].step(run.t, run.get("aso_active"), where="post", label="compensator active")
    axes[1].set_ylabel("active (1) / frozen (0)")
    for ax in axes:
        mark_events(ax, run)
    finish(fig, list(axes), run, "actuator saturation compensator", outdir, "aso")


def network(run, outdir):
    b, phi = run.get("b_hat"), run.get("Phi")
    fd, fh = run.get("F_d"), run.get("F_hat")
    n = fd.shape[1]
    fig, axes = plt.subplots(2 + n, 1, sharex=True, figsize=(9, 2.6 * (2 + n)))
    axes[0].semilogy(run.t, np.maximum(b.min(axis=1), 1e-300), label="min over nodes of b-hat")
    axes[0].semilogy(run.t, np.maximum(b.max(axis=1), 1e-300), label="max over nodes of b-hat")
    axes[0].set_ylabel("width b-hat [-]")
    axes[1].plot(run.t, phi.max(axis=1), label="max over nodes of Phi")
    axes[1].set_ylabel("Phi [-]")
    for j in range(n):
        axes[2 + j].plot(run.t, fd[:, j], lw=0.8, label=f"true F_d, joint {j + 1}")
        axes[2 + j].plot(run.t, fh[:, j], lw=0.8, label=f"estimate F-hat, joint {j + 1}")
        axes[2 + j].set_ylabel("[rad/s^2]")
    for ax in axes:
        mark_events(ax, run)
    finish(fig, list(axes), run, "ARBFNN", outdir, "network")


def lyapunov(run, outdir):
    V = run.get("V1")
    ctl = run.scenario["controller"]
    aso_p = ctl["aso"]
    alpha1 = aso_p["alpha1"]
    lam = (alpha1 + 1) / 2
    # kappa = min(2^lam K2, 2^lam k1), smallest diagonal entries (MODEL.md §11)
    kappa = min(2 ** lam * min(aso_p["K2"]), 2 ** lam * min(aso_p["k1"]))
    V0 = float(V[0])
    fig, ax = plt.subplots(1, 1, figsize=(9, 4))
    ax.semilogy(run.t, np.maximum(V, 1e-300), label="V1 = s's/2 + zeta'zeta/2")
    if kappa > 0 and V0 > 0:
        # Lemma 1 with eta = 0: V^(1-lam) decreases at least at rate kappa (1 - lam)
        base = V0 ** (1 - lam) - kappa * (1 - lam) * run.t
        bound = np.where(base > 0, np.maximum(base, 0) ** (1 / (1 - lam)), np.nan)
        T = V0 ** (1 - lam) / (kappa * (1 - lam))
        ax.semilogy(run.t, bound, "--", color="tab:red",
                    label=f"Theorem 1 bound (eta = 0), reaches 0 at T = {T:.3g} s")
    ax.set_ylabel("V1 [-]")
    mark_events(ax, run)
    finish(fig, [ax], run, "Lyapunov function V1", outdir, "lyapunov")


def main():
    if len(sys.argv) != 3:
        die("usage: plot_run.py RUN.h5 OUTDIR")
    run = Run(sys.argv[1])
    outdir = sys.argv[2]
    os.makedirs(outdir, exist_ok=True)
    tracking(run, outdir)
    torque(run, outdir)
    if run.has("zeta"):
        aso(run, outdir)
    if run.has("Phi"):
        network(run, outdir)
    # Theorem 1 is the ASO scheme's (eq 49): its kappa comes from K2 and k1
    if run.has("V1") and run.scenario.get("controller", {}).get("kind") == "cffop_fnitsmc_nn_aso":
        lyapunov(run, outdir)


if __name__ == "__main__":
    main()
