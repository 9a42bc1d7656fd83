#!/usr/bin/python3
"""Figures of one settle run (an HDF5 file written by `settle simulate -o`).

    tools/plot_run.py RUN.h5 OUTDIR [--report REPORT.json]

Writes, as PNG and SVG, every figure the run has data for (a figure or panel whose channels
the run does not have is left out):
  tracking    e1 and s per joint (one column per joint); with a report's tolerances the
              +-tol settling bands, a row zoomed onto each band, and the settling times
  torque      commanded tau_c and applied tau_m per joint, with the +-tau_max limits
  aso         ||zeta|| against the zeta0 ball, and whether the compensator is active
  network     the ARBFNN widths b-hat and outputs Phi, and F_d against the estimate F-hat
  lyapunov    V1 with the Theorem 1 bound curve (MODEL.md §11) and the report's bands; log
              y axis when V1 > 0 throughout, symmetric-log when it touches 0 (ASO runs, or any
              run with V1 when the report has theorem1 numbers)
Located events are marked on every time axis (one line collection per event kind; a kind
with many events on an axis is drawn as a thinned rug along the bottom instead). Prints one
line per file written.

--report REPORT.json (written by `settle verify`) adds what the verifier found. Only its
top-level object "plot" is read; every field may be missing or null:
  e1_tol, s_tol       per-joint tolerances: dashed +-tol lines on that joint's e1 / s axes
  settling            {"e1": [t or null per joint], "s": [...]}: dotted line at each time
  theorem1            {"t0", "V1_0", "kappa", "lambda", "eta", "theta", "band",
                      "practical_band"}: the bound max(0, V1_0^(1-l) - kappa (1-l)(t - t0))^(1/(1-l))
                      and horizontal lines at the reaching band and the practical band
  zeta0               radius of the ASO ball (instead of the scenario's)
  aso_freeze_time     vertical line "ASO froze" in the aso and torque figures
  phi_min             horizontal "Phi threshold" line on the max-Phi axes
A field of the wrong type is ignored with a warning on stderr. Errors (unreadable run file,
unreadable or unparsable report, bad arguments) are one line "plot_run.py: ..." and exit 2.

    tools/plot_run.py --serve

runs jobs from stdin for settle (data::JobServer): one JSON array of the arguments above per
line; each job's output, then a line "\x1esettle-job-done RC" with its exit status.
"""
import argparse
import json
import math
import os
import sys
import tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from atomic_files import save_figure  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

EVENT_COLOURS = {"sat_upper": "tab:red", "sat_lower": "tab:red", "xi": "tab:purple",
                 "theta1": "tab:green", "theta2": "tab:olive", "aso_ball": "tab:brown"}
# An event kind with more events than this on one axis is drawn as a rug along the bottom
# (full-height lines would hide the data), thinned to at most RUG_BINS ticks per axis.
FULL_LINES_MAX = 200
RUG_BINS = 600
# loc="best" looks at every plotted vertex; beyond this many rows use a fixed corner.
BEST_LEGEND_MAX_ROWS = 20000
PROG = "plot_run.py"


def die(msg):
    print(f"{PROG}: {msg}", file=sys.stderr)
    sys.exit(2)


def warn(msg):
    print(f"{PROG}: warning: {msg}", file=sys.stderr)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def dig(d, *keys):
    """d[k1][k2]... or None when any level is missing or not a table."""
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def finite_range(*arrays):
    """(min, max) over the finite values of the arrays, or None when there are none."""
    vals = [a[np.isfinite(a)] for a in arrays if a is not None]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    return min(float(v.min()) for v in vals), max(float(v.max()) for v in vals)


def unit_label(unit):
    return f"[{unit}]" if unit else "[-]"


# ----------------------------------------------------------------------------------------
# The report's "plot" block


class Report:
    """The optional "plot" object of a verify report. Every getter returns None (or a list of
    None) for a missing, null or non-finite field; a field of the wrong type is warned about
    once and treated as missing."""

    def __init__(self, path):
        self.path = path
        self.plot = {}
        self._warned = set()
        if path is None:
            return
        try:
            with open(path, "rb") as fh:
                raw = fh.read()
        except OSError as e:
            die(f"{path}: cannot read report ({e.strerror or e})")
        try:
            doc = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError as e:
            die(f"{path}: report is not UTF-8 ({e.reason} at byte {e.start})")
        except json.JSONDecodeError as e:
            die(f"{path}: report is not valid JSON ({e.msg} at line {e.lineno} column {e.colno})")
        except (ValueError, RecursionError) as e:
            die(f"{path}: report is not valid JSON ({type(e).__name__}: {e})")
        if not isinstance(doc, dict):
            die(f"{path}: report is not a JSON object at top level")
        plot = doc.get("plot")
        if plot is None:
            return
        if not isinstance(plot, dict):
            self._bad("plot", "an object")
            return
        self.plot = plot

    def _bad(self, where, expected):
        if where not in self._warned:
            self._warned.add(where)
            warn(f"{self.path}: {where} is not {expected}; ignored")

    def _get(self, *keys):
        """plot[k1][k2]...; None when missing, with a warning when a level is not an object."""
        d = self.plot
        for i, k in enumerate(keys):
            if d is None:
                return None
            if not isinstance(d, dict):
                self._bad("plot." + ".".join(keys[:i]), "an object")
                return None
            d = d.get(k)
        return d

    @staticmethod
    def _number(v):
        """float for a finite JSON number; None for null, NaN, +-Infinity; False otherwise."""
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return False
        try:
            v = float(v)
        except OverflowError:
            return None
        return v if math.isfinite(v) else None

    def number(self, *keys):
        v = self._number(self._get(*keys))
        if v is False:
            self._bad("plot." + ".".join(keys), "a number")
            return None
        return v

    def per_joint(self, n, *keys):
        """A list of n floats-or-None from a per-joint list (a single number applies to every
        joint; a short list leaves the remaining joints None)."""
        v = self._get(*keys)
        where = "plot." + ".".join(keys)
        if v is None:
            return [None] * n
        if not isinstance(v, list):
            x = self._number(v)
            if x is False:
                self._bad(where, "a list of numbers")
                x = None
            return [x] * n
        out = []
        for j in range(n):
            x = self._number(v[j]) if j < len(v) else None
            if x is False:
                self._bad(f"{where}[{j}]", "a number")
                x = None
            out.append(x)
        return out

    def times(self, *keys):
        """One or more times (a number or a list of numbers); [] when absent."""
        v = self._get(*keys)
        items = v if isinstance(v, list) else [v]
        out = []
        for x in items:
            x = self._number(x)
            if x is False:
                self._bad("plot." + ".".join(keys), "a number")
                continue
            if x is not None:
                out.append(x)
        return out


# ----------------------------------------------------------------------------------------
# The run file


class Run:
    def __init__(self, path):
        try:
            self.f = h5py.File(path, "r")
        except OSError as e:
            die(f"{path}: cannot open ({e})")
        try:
            if text(self.f.attrs.get("format", "")) != "settle-run":
                die(f"{path}: not a settle run file (no format = settle-run attribute)")
            self.t = np.asarray(self.f["time"][:], dtype=float)
            self.groups = [self.f[g] for g in ("signals", "states") if g in self.f]
            try:
                self.scenario = tomllib.loads(text(self.f.attrs.get("scenario_toml", "")))
            except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
                warn(f"{path}: scenario_toml does not parse ({e}); scenario values not used")
                self.scenario = {}
            self.name = text(self.f.attrs.get("scenario_name", "")) or os.path.basename(path)
            self._read_events()
        except (KeyError, OSError, ValueError, TypeError) as e:
            die(f"{path}: damaged settle run file ({type(e).__name__}: {e})")
        self.events_by_kind = {k: int(np.count_nonzero(self.ev_k == k)) for k in self.ev_kinds}

    def _read_events(self):
        ev = self.f.get("events")
        self.ev_t = np.zeros(0)
        self.ev_k = np.zeros(0, dtype=object)
        self.ev_c = np.zeros(0, dtype=np.int64)
        self.ev_kinds = []
        if ev is None or "time" not in ev or len(ev["time"]) == 0:
            return
        t = np.asarray(ev["time"][:], dtype=float)
        k = np.array([text(x) for x in ev["kind"][:]], dtype=object)
        c = np.asarray(ev["component"][:], dtype=np.int64) if "component" in ev else np.full(t.shape, -1)
        loc = np.asarray(ev["located"][:]) != 0 if "located" in ev else np.ones(t.shape, bool)
        self.ev_t, self.ev_k, self.ev_c = t[loc], k[loc], c[loc]
        self.ev_kinds = list(dict.fromkeys(self.ev_k.tolist()))  # order of first occurrence

    def _dataset(self, name):
        for g in self.groups:
            if name in g and isinstance(g[name], h5py.Dataset):
                return g[name]
        return None

    def has(self, name):
        d = self._dataset(name)
        return d is not None and d.ndim >= 1 and d.shape[0] == len(self.t) and len(self.t) > 0

    def get(self, name):
        """(N, rows) array for a vector channel (a 1-D dataset becomes one column); matrix
        channels keep their (N, rows, cols) shape."""
        a = np.asarray(self._dataset(name)[:], dtype=float)
        return a[:, None] if a.ndim == 1 else a

    def unit(self, name, default=""):
        d = self._dataset(name)
        return text(d.attrs["unit"]) if d is not None and "unit" in d.attrs else default

    def controller_kind(self):
        return dig(self.scenario, "controller", "kind")


# ----------------------------------------------------------------------------------------
# Drawing helpers


def new_figure(rows, cols, width, row_height):
    fig, axes = plt.subplots(rows, cols, sharex=True, figsize=(width, row_height * rows), squeeze=False)
    fig._settle_events = {}  # event kind -> legend proxy, for one figure-level legend
    return fig, axes


def mark_events(ax, run, joint=None):
    """Located events (of this joint, or of no joint) on a time axis, one LineCollection per
    kind: full-height thin lines, or for a kind with many events a thinned rug of ticks along
    the bottom of the axes (one lane per kind). Never changes the axis limits."""
    if not run.ev_t.size:
        return
    sel = np.ones(run.ev_t.shape, bool) if joint is None else (run.ev_c == -1) | (run.ev_c == joint)
    span = (run.t[-1] - run.t[0]) if run.t.size else 0.0
    fig = ax.figure
    lane = 0
    for kind in run.ev_kinds:
        t = np.sort(run.ev_t[sel & (run.ev_k == kind)])
        if not t.size:
            continue
        colour = EVENT_COLOURS.get(kind, "0.5")
        if t.size <= FULL_LINES_MAX:
            y0, y1, lw, alpha = 0.0, 1.0, 0.6, 0.5
        else:
            if span > 0:  # keep the first event in each of RUG_BINS bins along the time axis
                _, first = np.unique(np.floor((t - run.t[0]) / span * RUG_BINS), return_index=True)
                t = t[first]
            y0, y1, lw, alpha = 0.022 * lane, 0.022 * lane + 0.018, 0.8, 0.8
            lane += 1
        segs = np.empty((t.size, 2, 2))
        segs[:, 0, 0] = segs[:, 1, 0] = t
        segs[:, 0, 1], segs[:, 1, 1] = y0, y1
        ax.add_collection(LineCollection(segs, colors=colour, linewidths=lw, alpha=alpha, zorder=1,
                                         transform=ax.get_xaxis_transform()), autolim=False)
        if kind not in fig._settle_events:
            fig._settle_events[kind] = Line2D([], [], color=colour, lw=1.0, alpha=0.8)


def vline(ax, t, label, **kw):
    style = dict(color="k", ls=":", lw=1.1, zorder=3)
    style.update(kw)
    ax.axvline(t, label=label, **style)


def hband(ax, tol, label, **kw):
    """Dashed horizontal lines at +tol and -tol, one legend entry."""
    style = dict(color="tab:green", ls="--", lw=0.9, zorder=3)
    style.update(kw)
    ax.axhline(tol, label=label, **style)
    ax.axhline(-tol, **style)


def finish(fig, axes, run, title, outdir, stem):
    for ax in axes:
        if ax.get_subplotspec().is_last_row():
            ax.set_xlabel("time t [s]")
    best = len(run.t) <= BEST_LEGEND_MAX_ROWS
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best" if best else "upper right", fontsize=7, ncol=2, framealpha=0.8)
    fig.suptitle(f"{run.name}: {title}")
    bottom = 0.0
    if fig._settle_events:
        kinds = list(fig._settle_events)
        labels = [f"event: {k} ({run.events_by_kind[k]})" for k in kinds]
        fig.legend([fig._settle_events[k] for k in kinds], labels, loc="lower center",
                   ncol=min(len(kinds), 6), fontsize=7, frameon=False,
                   title="located events (number in the run)", title_fontsize=7)
        bottom = 0.55 / fig.get_figheight()
    fig.tight_layout(rect=(0, bottom, 1, 1))
    save_figure(fig, os.path.join(outdir, stem), die)  # complete or absent
    plt.close(fig)


# ----------------------------------------------------------------------------------------
# Figures


def tracking(run, rep, outdir):
    s_label = "FNITSM surface s" if run.has("e1") else "sliding variable s"
    specs = [("e1", "tracking error e1", "rad"), ("s", s_label, "rad/s")]
    panels = []  # (name, label, data, tols, settle times, zoom row?)
    for name, label, unit in specs:
        if not run.has(name):
            continue
        data = run.get(name)
        if data.ndim != 2:
            continue
        n = data.shape[1]
        tols = [abs(x) if x else None for x in rep.per_joint(n, f"{name}_tol")]
        settled = rep.per_joint(n, "settling", name)
        peak = [finite_range(data[:, j]) for j in range(n)]
        # The band is invisible next to the transient when it is much smaller: add a zoom row.
        zoom = any(tol and pk and max(abs(pk[0]), abs(pk[1])) > 10 * tol for tol, pk in zip(tols, peak))
        u = unit_label(run.unit(name, unit))
        panels.append((name, f"{label} {u}", data, tols, settled, False))
        if zoom:
            panels.append((name, f"{name} {u}, zoomed on the band", data, tols, settled, True))
    if not panels:
        return
    n = max(p[2].shape[1] for p in panels)
    fig, axes = new_figure(len(panels), n, 5.5 * n if n > 1 else 9, 2.8)
    used = []
    for r, (name, label, data, tols, settled, zoom) in enumerate(panels):
        for j in range(n):
            ax = axes[r][j]
            if j >= data.shape[1]:
                ax.set_visible(False)
                continue
            used.append(ax)
            ax.plot(run.t, data[:, j], lw=0.9, label=f"{name}, joint {j + 1}" if n > 1 or run.has("e1") else name)
            tol = tols[j]
            if tol:
                hband(ax, tol, f"settling band ±{tol:.3g}")
                if zoom:
                    ax.set_ylim(-4 * tol, 4 * tol)
            elif zoom:  # another joint has a band to zoom on; this one is shown in full
                ax.text(0.02, 0.05, f"no {name} tolerance for joint {j + 1}: full scale",
                        transform=ax.transAxes, fontsize=7, color="0.3")
            if settled[j] is not None:
                vline(ax, settled[j], f"settled t = {settled[j]:.4g} s")
            mark_events(ax, run, j)
            ax.set_ylabel(label)
    finish(fig, used, run, "tracking", outdir, "tracking")


def torque(run, rep, outdir):
    tc = run.get("tau_c") if run.has("tau_c") else None
    tm = run.get("tau_m") if run.has("tau_m") else None
    if (tc is None or tc.ndim != 2) and (tm is None or tm.ndim != 2):
        return
    n = (tc if tc is not None else tm).shape[1]
    tau_max = dig(run.scenario, "plant", "tau_max")
    if isinstance(tau_max, (int, float)) and not isinstance(tau_max, bool):
        tau_max = [tau_max] * n
    if not (isinstance(tau_max, list) and len(tau_max) >= n
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in tau_max[:n])):
        tau_max = None
    froze = rep.times("aso_freeze_time")
    fig, axes = new_figure(n, 1, 9, 3.0)
    for j in range(n):
        ax = axes[j][0]
        if tc is not None:
            ax.plot(run.t, tc[:, j], lw=0.8, color="0.5", label="commanded tau_c")
        if tm is not None:
            ax.plot(run.t, tm[:, j], lw=1.0, color="tab:blue", label="applied tau_m")
        if tau_max is not None:
            tmax = abs(float(tau_max[j]))
            for s in (1, -1):
                ax.axhline(s * tmax, color="tab:red", ls="--", lw=0.8,
                           label="limit +-tau_max" if s == 1 else None)
            # Always show the limits; clip the commanded torque's excursions at 3 tau_max.
            rng = finite_range(tc[:, j] if tc is not None else tm[:, j])
            if rng is not None and tmax > 0:
                lim = 3 * tmax
                lo = max(-lim, min(-1.1 * tmax, rng[0] * 1.05))
                hi = min(lim, max(1.1 * tmax, rng[1] * 1.05))
                ax.set_ylim(lo, hi)
        for i, t in enumerate(froze):
            vline(ax, t, f"ASO froze (t = {t:.4g} s)" if i == 0 else None, color="tab:brown", ls="-.")
        ax.set_ylabel(f"joint {j + 1} torque {unit_label(run.unit('tau_m', 'N m'))}")
        mark_events(ax, run, j)
    title = "torque (tau_c clipped to 3 tau_max in view)" if tau_max is not None and tc is not None else "torque"
    finish(fig, [a[0] for a in axes], run, title, outdir, "torque")


def aso(run, rep, outdir):
    z = run.get("zeta")
    zeta0 = rep.number("zeta0")
    if zeta0 is None:
        zeta0 = dig(run.scenario, "controller", "aso", "zeta0")
        zeta0 = float(zeta0) if isinstance(zeta0, (int, float)) and not isinstance(zeta0, bool) else None
    active = run.get("aso_active") if run.has("aso_active") else None
    froze = rep.times("aso_freeze_time")
    fig, axes = new_figure(2 if active is not None else 1, 1, 9, 2.8)
    axes = [a[0] for a in axes]
    norm = np.linalg.norm(z.reshape(len(run.t), -1), axis=1)
    axes[0].plot(run.t, norm, label="||zeta||")
    if zeta0 is not None:
        axes[0].axhline(zeta0, color="tab:red", ls="--", label=f"ball radius zeta0 = {zeta0:.3g}")
    axes[0].set_ylabel(f"||zeta|| {unit_label(run.unit('zeta'))}")
    if active is not None:
        axes[1].step(run.t, active[:, 0], where="post", label="compensator active")
        axes[1].set_ylabel("active (1) / frozen (0)")
        axes[1].set_ylim(-0.1, 1.1)
    for ax in axes:
        for i, t in enumerate(froze):
            vline(ax, t, f"ASO froze (t = {t:.4g} s)" if i == 0 else None, color="tab:brown", ls="-.")
        mark_events(ax, run)
    finish(fig, axes, run, "actuator saturation compensator", outdir, "aso")


def network(run, rep, outdir):
    b = run.get("b_hat") if run.has("b_hat") else None
    phi = run.get("Phi") if run.has("Phi") else None
    fd = run.get("F_d") if run.has("F_d") else None
    fh = run.get("F_hat") if run.has("F_hat") else None
    N = len(run.t)
    b = b.reshape(N, -1) if b is not None and b.size else None
    phi = phi.reshape(N, -1) if phi is not None and phi.size else None
    nf = max(x.shape[1] for x in (fd, fh) if x is not None and x.ndim == 2) if (fd is not None or fh is not None) else 0
    rows = (b is not None) + (phi is not None) + nf
    if rows == 0:
        return
    phi_min = rep.number("phi_min")
    fig, axes = new_figure(rows, 1, 9, 2.6)
    axes = [a[0] for a in axes]
    r = 0
    if b is not None:
        ax = axes[r]
        r += 1
        lo, hi = b.min(axis=1), b.max(axis=1)
        if np.all(lo[np.isfinite(lo)] > 0):
            ax.set_yscale("log")
        ax.plot(run.t, lo, label="min over nodes of b-hat")
        ax.plot(run.t, hi, label="max over nodes of b-hat")
        ax.set_ylabel(f"width b-hat {unit_label(run.unit('b_hat'))}")
    if phi is not None:
        ax = axes[r]
        r += 1
        ax.plot(run.t, phi.max(axis=1), label="max over nodes of Phi")
        if phi_min is not None:
            ax.axhline(phi_min, color="tab:red", ls="--", lw=0.9, label=f"Φ threshold = {phi_min:.3g}")
        ax.set_ylabel(f"max Phi {unit_label(run.unit('Phi'))}")
    unit = unit_label(run.unit("F_d", run.unit("F_hat", "rad/s^2")))
    for j in range(nf):
        ax = axes[r + j]
        if fd is not None and j < fd.shape[1]:
            ax.plot(run.t, fd[:, j], lw=0.8, label=f"true F_d, joint {j + 1}")
        if fh is not None and j < fh.shape[1]:
            ax.plot(run.t, fh[:, j], lw=0.8, label=f"estimate F-hat, joint {j + 1}")
        ax.set_ylabel(f"joint {j + 1} F {unit}")
    for ax in axes:
        mark_events(ax, run)
    finish(fig, axes, run, "ARBFNN", outdir, "network")


def theorem1_defaults(run):
    """kappa and lambda of Theorem 1 from the scenario (ASO scheme only), else None."""
    aso_p = dig(run.scenario, "controller", "aso")
    try:
        lam = (float(aso_p["alpha1"]) + 1) / 2
        # kappa = min(2^lam K2, 2^lam k1), smallest diagonal entries (MODEL.md §11)
        kappa = min(2 ** lam * min(aso_p["K2"]), 2 ** lam * min(aso_p["k1"]))
        return float(kappa), lam
    except (KeyError, TypeError, ValueError):
        return None, None


def lyapunov(run, rep, outdir):
    V = run.get("V1")[:, 0]
    t = run.t
    kappa, lam = rep.number("theorem1", "kappa"), rep.number("theorem1", "lambda")
    if kappa is None or lam is None:
        k0, l0 = theorem1_defaults(run)
        kappa = kappa if kappa is not None else k0
        lam = lam if lam is not None else l0
    t0 = rep.number("theorem1", "t0")
    t0_given = t0 is not None
    if t0 is None:
        t0 = 0.0 if t[0] <= 0.0 else float(t[0])
    V0 = rep.number("theorem1", "V1_0")
    if V0 is None:
        V0 = float(V[0]) if t0 <= t[0] else float(np.interp(t0, t, V))
    eta = rep.number("theorem1", "eta")
    theta = rep.number("theorem1", "theta")
    band = rep.number("theorem1", "band")
    pband = rep.number("theorem1", "practical_band")

    finite = V[np.isfinite(V)]
    log = finite.size > 0 and bool(np.all(finite > 0))
    fig, axes = new_figure(1, 1, 9, 4)
    ax = axes[0][0]
    scale = ""
    if log:
        ax.set_yscale("log")
        scale = " (log scale)"
    elif finite.size and np.all(finite >= 0) and finite.max() > 0:
        # Zeros rule out a log axis; a symmetric-log one keeps small levels (the bands) visible.
        levels = [x for x in (band, pband) if x is not None and x > 0] + [float(finite[finite > 0].min())]
        linthresh = max(min(levels), 1e-12 * float(finite.max()))
        ax.set_yscale("symlog", linthresh=linthresh)
        scale = f" (symlog scale, linear below {linthresh:.2g})"
    ax.plot(t, V, label="V1 = s's/2 + zeta'zeta/2" if run.has("zeta") else "V1 = s's/2")
    if kappa is not None and lam is not None and kappa > 0 and 0 < lam < 1 and V0 > 0:
        # Lemma 1: V^(1-lam) decreases at least at rate kappa (1 - lam) from V1_0 at t0
        tt = t[t >= t0]
        base = V0 ** (1 - lam) - kappa * (1 - lam) * (tt - t0)
        bound = np.maximum(base, 0) ** (1 / (1 - lam))
        if log:
            bound = np.where(base > 0, bound, np.nan)
        T = t0 + V0 ** (1 - lam) / (kappa * (1 - lam))
        eta_s = "eta = 0" if not eta else f"η = {eta:.3g}"
        ax.plot(tt, bound, "--", color="tab:red",
                label=f"Theorem 1 bound ({eta_s}, κ = {kappa:.3g}, λ = {lam:.3g}), reaches 0 at T = {T:.3g} s")
    if band is not None and band > 0:
        ax.axhline(band, color="tab:green", ls="--", lw=0.9, label=f"reaching band = {band:.3g}")
    if pband is not None and pband > 0:
        th = f"{theta:.3g}" if theta is not None else "?"
        ax.axhline(pband, color="tab:orange", ls="-.", lw=0.9,
                   label=f"practical band (η>0, θ={th}) = {pband:.3g}")
    if t0_given and t0 > t[0]:
        vline(ax, t0, f"Theorem 1 from t0 = {t0:.4g} s", color="0.4", lw=0.9)
    if scale.startswith(" (symlog"):
        ax.set_ylim(bottom=0)  # after plotting, so the top still follows the data
    ax.set_ylabel(f"V1 {unit_label(run.unit('V1'))}{scale}")
    mark_events(ax, run)
    finish(fig, [ax], run, "Lyapunov function V1", outdir, "lyapunov")


class Parser(argparse.ArgumentParser):
    def error(self, message):
        die(f"{message} (usage: {PROG} RUN.h5 OUTDIR [--report REPORT.json])")


def main(argv=None):
    ap = Parser(prog=PROG, description="Figures (PNG and SVG) of one settle run file.")
    ap.add_argument("run", metavar="RUN.h5", help="run file written by `settle simulate -o`")
    ap.add_argument("outdir", metavar="OUTDIR", help="directory for the figures (created if missing)")
    ap.add_argument("--report", metavar="REPORT.json",
                    help="verify report whose \"plot\" object adds bands, settling times and bounds")
    args = ap.parse_args(argv)
    rep = Report(args.report)
    run = Run(args.run)
    try:
        draw_all(run, rep, args)
    finally:
        run.f.close()


def draw_all(run, rep, args):
    try:
        os.makedirs(args.outdir, exist_ok=True)
    except OSError as e:
        die(f"{args.outdir}: cannot create output directory ({e.strerror or e})")
    if len(run.t) == 0:
        warn(f"{args.run}: no output rows; no figures written")
        return
    figures = [("tracking", tracking, True),
               ("torque", torque, True),
               ("aso", aso, run.has("zeta")),
               ("network", network, run.has("Phi") or run.has("b_hat") or run.has("F_hat"))]
    # Theorem 1 is the ASO scheme's (eq 49): its kappa comes from K2 and k1; a report's
    # theorem1 numbers draw it for any run with V1.
    t1 = dig(rep.plot, "theorem1")
    figures.append(("lyapunov", lyapunov, run.has("V1") and (
        run.controller_kind() == "cffop_fnitsmc_nn_aso" or (isinstance(t1, dict) and any(
            v is not None for v in t1.values())))))
    for _, draw, wanted in figures:
        if not wanted:
            continue
        draw(run, rep, args.outdir)


DONE = "\x1esettle-job-done"


def serve():
    """settle's figure server (data::JobServer): one job per line of stdin, a JSON array of the
    arguments main() takes; each job's output, then a line DONE RC. One Python for every job of
    a reproduction, instead of starting Python and importing matplotlib for each."""
    for line in sys.stdin:
        rc = 0
        try:
            main([str(a) for a in json.loads(line)])
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        except Exception as e:  # a job's failure is its own: the server goes on
            print(f"{PROG}: {type(e).__name__}: {e}", file=sys.stderr)
            rc = 1
        finally:
            plt.close("all")
        sys.stderr.flush()
        print(f"{DONE} {rc}", flush=True)


if __name__ == "__main__":
    if sys.argv[1:] == ["--serve"]:
        serve()
    else:
        main()
