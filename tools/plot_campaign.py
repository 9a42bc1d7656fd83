#!/usr/bin/python3
"""Figures of one settle campaign (campaign.h5 written by `settle campaign`).

    tools/plot_campaign.py CAMPAIGN.h5 STEM

Writes, each as PNG and SVG:
  STEM.map      two-input grids and adaptive grids: the peak |e1| after measures.peak_after
                (log scale) over the two inputs, each grid point painted over the square its
                lattice level gives it, with the boundary where the map's claim flips; failed
                runs hatched
  STEM.ecdf     the empirical CDF of the located settling times of |e1| and |s| (runs that
                never settle at the right edge), with each settles_by claim's time drawn in;
                with the ASO, beside it the ECDF of V1's located reaching time against the
                ECDF of each sample's own eq 36 bound (Lyapunov, Theorem 1)
  STEM.hist     a histogram of the robustness of every claim, the failure side shaded
and STEM.html, a self-contained report (the figures embedded): the campaign, its inputs, the
status counts, every claim with its failure fraction, Clopper-Pearson interval, one-sided
bound and worst sample.
Prints one line per file written; errors are one line on stderr and exit 1.
"""
import sys

import numpy as np

import base64
import html
import io

from atomic_files import save_figure, write_text


FIGURES = []  # (stem, caption, png bytes) of every figure written, for the HTML report


def save(fig, stem, caption):
    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format="png")
    FIGURES.append((stem, caption, buf.getvalue()))
    save_figure(fig, stem, die)


def ecdf(sorted_values, n):
    """The steps of an empirical CDF over n samples (the values that never occur, such as runs
    that never settle, are left out): from 0 at the first value to k/n at the k-th."""
    if len(sorted_values) == 0:
        return np.array([]), np.array([])
    return np.concatenate([sorted_values[:1], sorted_values]), np.arange(0, len(sorted_values) + 1) / n


def die(msg):
    print(f"plot_campaign.py: {msg}", file=sys.stderr)
    sys.exit(1)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def main():
    if len(sys.argv) != 3:
        die("usage: plot_campaign.py CAMPAIGN.h5 STEM")
    path, stem = sys.argv[1], sys.argv[2]
    try:
        import h5py
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        die(f"needs h5py and matplotlib ({e})")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        die(f"{path}: cannot open ({e})")
    with f:
        if text(f.attrs.get("format", "")) != "settle-campaign":
            die(f"{path}: not a settle campaign file")
        done = f["samples/done"][:] == 1
        if not done.any():
            die(f"{path}: no sample recorded yet")
        names = [text(n) for n in f["inputs/name"][:]]
        x = f["inputs/x"][:]
        status = f["samples/status"][:]
        peak = f["measures/peak_e1"][:]
        settle_e1 = f["measures/settle_e1"][:]
        settle_s = f["measures/settle_s"][:]
        reach_v1 = f["measures/reach_v1"][:] if "reach_v1" in f["measures"] else np.full(len(done), np.nan)
        bound36 = f["measures/bound_eq36"][:] if "bound_eq36" in f["measures"] else np.full(len(done), np.nan)
        rob = f["claims/robustness"][:]
        cnames = [text(n) for n in f["claims/name"][:]]
        ckinds = [text(n) for n in f["claims/kind"][:]]
        sampler = text(f.attrs["sampler"])
        dist = [text(n) for n in f["inputs/distribution"][:]]
        cdesc = [text(n) for n in f["claims/description"][:]]
        stats = {k: f["claims/" + k][:] for k in ("evaluated", "failures", "fraction", "lower", "upper", "upper_one_sided", "worst",
                                                  "worst_sample")}
        attrs = {k: (text(v) if isinstance(v, (bytes, str)) else v) for k, v in f.attrs.items()
                 if k not in ("campaign_toml", "base_scenario_toml")}
        messages = [text(m) for m in f["samples/message"][:]]
        toml_text = text(f.attrs["campaign_toml"])
        title = text(f.attrs["campaign_name"])

    # --- the map ------------------------------------------------------------------------------
    if sampler in ("grid", "adaptive_grid") and len(names) == 2:
        import tomllib
        spec = tomllib.loads(toml_text)
        sampling = spec.get("sampling", {})
        claim = sampling.get("claim", cnames[0])
        k = cnames.index(claim) if claim in cnames else 0
        xs, ys = np.unique(x[done, 0]), np.unique(x[done, 1])
        # The finest lattice the points lie on, and each point's spacing (its level).
        lo, hi = x[done].min(axis=0), x[done].max(axis=0)
        n = np.sqrt(len(done)).round().astype(int) if sampler == "adaptive_grid" else None
        fig, ax = plt.subplots(figsize=(7.2, 5.6))
        vals = np.where(np.isfinite(peak) & (peak > 0), peak, np.nan)
        vmin = np.nanmin(vals[done]) if np.isfinite(vals[done]).any() else 1e-6
        vmax = np.nanmax(vals[done]) if np.isfinite(vals[done]).any() else 1.0
        norm = matplotlib.colors.LogNorm(vmin=max(vmin, 1e-12), vmax=max(vmax, vmin * 10))
        cmap = plt.get_cmap("viridis")
        if sampler == "adaptive_grid":
            m = int(n)
            dx, dy = (hi - lo) / (m - 1)
            idx = np.flatnonzero(done)
            ix, iy = idx // m, idx % m
            # the level of a point: the largest power of two dividing both lattice indices
            def spacing(a, b):
                s = 1
                while s < m and a % (2 * s) == 0 and b % (2 * s) == 0:
                    s *= 2
                return min(s, m - 1)
            order = sorted(range(len(idx)), key=lambda j: -spacing(ix[j], iy[j]))
            for j in order:
                s = spacing(ix[j], iy[j])
                i = idx[j]
                c = "lightgrey" if not np.isfinite(vals[i]) else cmap(norm(vals[i]))
                ax.add_patch(matplotlib.patches.Rectangle((x[i, 0] - s * dx / 2, x[i, 1] - s * dy / 2), s * dx, s * dy,
                                                          facecolor=c, edgecolor="none",
                                                          hatch="xx" if status[i] != 0 else None))
            ax.scatter(x[done, 0], x[done, 1], s=2, c="k", alpha=0.3, label=f"{done.sum()} runs")
        else:
            grid = np.full((len(xs), len(ys)), np.nan)
            for i in np.flatnonzero(done):
                grid[np.searchsorted(xs, x[i, 0]), np.searchsorted(ys, x[i, 1])] = vals[i]
            ax.pcolormesh(xs, ys, grid.T, norm=norm, cmap=cmap, shading="nearest")
        # The boundary: where the claim's robustness changes sign between neighbouring points.
        holds = rob[:, k] >= 0
        xi, yi = x[done, 0], x[done, 1]
        try:
            ax.tricontour(xi, yi, holds[done].astype(float), levels=[0.5], colors="r", linewidths=1.5)
        except Exception:  # a claim that holds (or fails) everywhere has no boundary
            pass
        ax.plot([], [], "r-", label=f"boundary of {cnames[k]}")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="peak |e1| after measures.peak_after [rad]")
        ax.set_title(f"{title}: {cnames[k]} holds on {int(holds[done].sum())} of {int(done.sum())} points")
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        save(fig, f"{stem}.map", f"where {cnames[k]} holds over {names[0]} and {names[1]}")
        plt.close(fig)

    # --- the ECDF of the settling times ------------------------------------------------------
    # With the ASO, a second panel: V1's reaching time against each sample's own eq 36 bound.
    theorem1 = np.isfinite(bound36[done]).any()
    fig, axes = plt.subplots(1, 2 if theorem1 else 1, figsize=(12.4 if theorem1 else 7.2, 4.2), squeeze=False)
    ax = axes[0][0]
    drew = False
    for name, v in (("|e1|", settle_e1[done]), ("|s|", settle_s[done])):
        if np.isnan(v).all():
            continue
        v = v[~np.isnan(v)]
        finite = np.sort(v[np.isfinite(v)])
        ax.step(*ecdf(finite, len(v)), where="post", label=f"{name}: {len(finite)} of {len(v)} settle")
        drew = True
    spec_claims = []
    try:
        import tomllib
        spec_claims = tomllib.loads(toml_text).get("claim", [])
    except Exception:
        pass
    for c in spec_claims:
        if c.get("kind") == "settles_by":
            ax.axvline(c["by"], color="r", ls="--", lw=1)
            ax.text(c["by"], 0.02, f" {c.get('name', 'settles_by')}", color="r", fontsize=8, rotation=90, va="bottom")
    if drew:
        ax.set_xlabel("located settling time [s]")
        ax.set_ylabel("fraction of the samples")
        ax.set_ylim(0, 1.02)
        ax.set_title(f"{title}: settling times (ECDF)")
        ax.legend(loc="lower right", fontsize=8)
    if theorem1:
        ax = axes[0][1]
        # The runs that finished (the claim counts the others as failures, robustness -inf, and
        # so does not compare their times); a time at t0 = 0 is drawn at the axis' left end.
        have = done & np.isfinite(bound36) & (status == 0)
        r, b = reach_v1[have], bound36[have]
        positive = np.concatenate([r[np.isfinite(r) & (r > 0)], b[b > 0]])
        floor = positive.min() / 2 if len(positive) else 1e-3
        r, b = np.where(r > 0, r, floor), np.where(b > 0, b, floor)
        n = len(r)
        reached = np.sort(r[np.isfinite(r)])
        ax.step(*ecdf(reached, n), where="post", color="tab:blue", label=f"V1 reaches its band: {len(reached)} of {n}")
        ax.step(*ecdf(np.sort(b), n), where="post", color="r", ls="--", label="eq 36's bound, each sample's own V1(0)")
        within = int(np.sum(np.isfinite(r) & (r <= b)))
        ax.set_xscale("log")
        ax.set_xlabel("time [s] (log)")
        ax.set_ylabel("fraction of the samples")
        ax.set_ylim(0, 1.02)
        stopped = int((done & np.isfinite(bound36) & (status != 0)).sum())
        ax.set_title(f"Theorem 1: {within} of {n} finished runs reach within their own bound"
                     + (f" ({stopped} stopped early)" if stopped else ""), fontsize=10)
        ax.legend(loc="lower right", fontsize=8)
        drew = True
    if drew:
        fig.tight_layout()
        save(fig, f"{stem}.ecdf", "the located settling times (ECDF)" + (" and V1's reaching time against eq 36's bound" if theorem1 else ""))
    plt.close(fig)

    # --- the robustness of each claim ---------------------------------------------------------
    fig, axes = plt.subplots(1, len(cnames), figsize=(3.2 * len(cnames) + 0.8, 3.4), squeeze=False)
    for k, ax in enumerate(axes[0]):
        r = rob[done, k]
        r = r[~np.isnan(r)]
        fails = int((r < 0).sum())
        finite = r[np.isfinite(r)]
        if len(finite):
            ax.hist(finite, bins=30, color="tab:blue")
        ax.axvspan(min(finite.min() if len(finite) else -1, 0), 0, color="r", alpha=0.1)
        ax.axvline(0, color="r", lw=1)
        ax.set_title(f"{cnames[k]} ({ckinds[k]})\n{fails} of {len(r)} fail" + (f", {len(r) - len(finite)} at -inf" if len(r) > len(finite) else ""),
                     fontsize=8)
        ax.set_xlabel("robustness")
    fig.tight_layout()
    save(fig, f"{stem}.hist", "the robustness of each claim")
    plt.close(fig)

    # --- the self-contained report -----------------------------------------------------------
    e = html.escape
    conf = float(attrs.get("confidence", 0.95))
    counts = {}
    legend = {-1: "not_run", 0: "ok", 1: "terminated", 2: "solver_failure", 3: "zeno", 4: "event_limit", 5: "step_limit",
              6: "wall_limit", 7: "interrupted", 8: "diverged", 100: "build_error"}
    for st in status[done]:
        counts[legend.get(int(st), str(st))] = counts.get(legend.get(int(st), str(st)), 0) + 1
    rows = []
    for k, name in enumerate(cnames):
        w = int(stats["worst_sample"][k])
        at = ", ".join(f"{names[j]} = {x[w, j]:.6g}" for j in range(len(names))) if w >= 0 else "-"
        rows.append(f"<tr><td>{e(name)}</td><td>{e(cdesc[k])}</td><td>{int(stats['failures'][k])}/{int(stats['evaluated'][k])}</td>"
                    f"<td>{stats['fraction'][k]:.4g}</td><td>[{stats['lower'][k]:.4g}, {stats['upper'][k]:.4g}]</td>"
                    f"<td>{stats['upper_one_sided'][k]:.4g}</td><td>{stats['worst'][k]:.4g}</td><td>{e(at)}</td></tr>")
    failed = [(i, messages[i]) for i in np.flatnonzero(done) if status[i] != 0][:20]
    page = ["<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>settle campaign " + e(title) + "</title>",
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}table{border-collapse:collapse;font-size:90%}"
            "td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}img{max-width:100%}figure{margin:1em 0}</style></head><body>",
            f"<h1>settle campaign: {e(title)}</h1>",
            f"<p>{e(str(attrs.get('campaign_path', '')))} on {e(str(attrs.get('base_scenario_path', '')))}; {int(done.sum())} of "
            f"{len(done)} samples recorded ({e(sampler)}, state {e(str(attrs.get('state', '')))}); settle {e(str(attrs.get('settle_version', '')))} "
            f"({e(str(attrs.get('git_revision', '')))}), {e(str(attrs.get('created_utc', '')))}.</p>",
            "<h2>Inputs</h2><table><tr><th>input</th><th>distribution</th></tr>"
            + "".join(f"<tr><td>{e(n)}</td><td>{e(d)}</td></tr>" for n, d in zip(names, dist)) + "</table>",
            "<h2>Runs</h2><p>" + e(", ".join(f"{k} {v}" for k, v in sorted(counts.items()))) + "</p>",
            f"<h2>Claims</h2><p>Failure fractions with the exact Clopper-Pearson interval at {100 * conf:g} % and the one-sided upper "
            "bound on the failure probability; robustness is the signed margin to violation (&lt; 0 fails)."
            + (" On a grid the fractions are of the points run, not probabilities." if sampler in ("grid", "adaptive_grid") else "")
            + "</p><table><tr><th>claim</th><th>what</th><th>failures</th><th>fraction</th><th>interval</th><th>upper, one-sided</th>"
            "<th>worst robustness</th><th>worst sample</th></tr>" + "".join(rows) + "</table>"]
    if failed:
        page.append("<h2>Runs that were not ok (first 20)</h2><table><tr><th>sample</th><th>message</th></tr>"
                    + "".join(f"<tr><td>{i}</td><td>{e(m)}</td></tr>" for i, m in failed) + "</table>")
    page.append("<h2>Figures</h2>")
    for fstem, cap, png in FIGURES:
        page.append(f"<figure><img alt=\"{e(cap)}\" src=\"data:image/png;base64,{base64.b64encode(png).decode()}\">"
                    f"<figcaption>{e(cap)}</figcaption></figure>")
    page.append("</body></html>\n")
    try:
        write_text(f"{stem}.html", "\n".join(page))
    except OSError as err:
        die(f"{stem}.html: cannot write ({err.strerror or err})")
    print(f"wrote {stem}.html")


if __name__ == "__main__":
    main()
