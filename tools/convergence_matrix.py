#!/usr/bin/python3
"""The convergence matrix of issue 12: continuous mode against the h -> 0 limit of sampled data.

For every shipped arm controller and approach law, with and without an active actuator (or
output) limit, and where the switching term alone exceeds the limit, this runs settle in
continuous mode and in sampled-data mode at h = 1e-3, 1e-4, 1e-5, estimates the h -> 0 limit
of the sampled sequence on IAE, ISV(tau_m) and the final state, and says whether the
continuous run lies within that estimate.

    tools/convergence_matrix.py [--settle build/settle] [--out DIR] [--quick]

Limit and estimate per quantity, for a zero-order hold (first order in h), with the steps a
factor r = 10 apart: where the sequence is monotone and contracting, L = X3 + (X3 - X2) / 9
with the whole last difference |X3 - X2| as its error (generous); where it is not (a
chattering quantity, whose O(h) error changes sign), L = X3 with max(|X3 - X2|, |X2 - X1| / r).
A quantity agrees when |C - L| <= that estimate + |C - C'| + 1e-9 max(1, |L|), where C' is the
continuous run 100 times tighter (the continuous run's own error). With --before TREE (a
checkout before issue 12, built in TREE/build) the table also shows the old continuous runs. Writes DIR/matrix.md and DIR/matrix.json;
prints the table. --quick uses h = 1e-3, 3e-4, 1e-4 (ratio 10/3) and 1 s arm runs: a check that
the tool runs, not a verdict. Its sequences are not yet asymptotic for the baselines (AFNITSMC's
q2' at 1 s: -0.0929887, -0.0929397, -0.0929475 at h = 1e-4, 3e-5, 1e-5 against the
continuous -0.0929484), so its estimates can be far too small.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

try:
    import h5py
except ImportError:
    sys.exit("convergence_matrix: needs Debian's python3-h5py (/usr/bin/python3)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ARM = "paper_case1.toml"
CASE2 = "paper_case2_aso.toml"
APPROACH = "approach_fig4.toml"


def cases(quick):
    arm_t = "1.0" if quick else "3.0"
    out = []
    unlimited = ["plant.tau_max=[1e4, 1e4]"]
    for kind, base in [("cffop_fnitsmc", ARM), ("afnitsmc", ARM), ("anftsmc", ARM), ("cffop_fnitsmc_nn", CASE2),
                       ("cffop_fnitsmc_nn_aso", CASE2)]:
        sets = [f'controller.kind="{kind}"', f"solver.t_final={arm_t}"]
        out.append((kind, "tau_max 30 (active)", base, sets))
        out.append((kind, "no limit", base, sets + unlimited))
    # The switching term alone beyond the limit: large k-hat(0), from a start on the reference.
    out.append(("afnitsmc", "k0 = 5: M-hat k sign(s) > 30", ARM,
                ['controller.kind="afnitsmc"', "controller.afnitsmc.k0=[5.0, 5.0]", "plant.q0=[0.2, 2.0]", f"solver.t_final={arm_t}"]))
    out.append(("anftsmc", "k0 = 4.2: M-hat rho sign(s) > 30", ARM,
                ['controller.kind="anftsmc"', "controller.anftsmc.k0=[4.2, 0.0, 0.0]", "plant.q0=[0.2, 2.0]", f"solver.t_final={arm_t}"]))
    for law in ["cffop", "exponential", "power_rate", "fast_power", "double_power", "super_twisting"]:
        sets = [f'approach.law="{law}"']
        out.append((law, "u_max 30 (inactive)", APPROACH, sets))
        out.append((law, "u_max 8 (active)", APPROACH, sets + ["approach.u_max=8.0"]))
    out.append(("exponential", "rho2 = 40 > u_max = 30", APPROACH, ['approach.law="exponential"', "approach.rho2=40.0"]))
    return out


def run(settle, scenario, sets, mode, step, tmp, root=ROOT, tighter=1.0):
    path = os.path.join(tmp, "run.h5")
    cmd = [settle, "simulate", os.path.join(root, "data", "scenarios", scenario), "-o", path, "--mode", mode]
    if tighter != 1.0:
        cmd += ["--set", f"solver.rtol={1e-8 / tighter if scenario != APPROACH else 1e-10 / tighter!r}",
                "--set", f"solver.atol={1e-10 / tighter if scenario != APPROACH else 1e-12 / tighter!r}"]
    if mode == "sampled":
        cmd += ["--step", repr(step), "--set", "solver.max_events=1000000000"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        return {"error": p.stdout.strip().splitlines()[-1] if p.stdout.strip() else f"exit {p.returncode}"}
    with h5py.File(path, "r") as f:
        iae = [float(v) for v in f["metrics/IAE"][:]]
        isv = [float(v) for v in f["metrics/ISV_tau_m"][:]]
        state = []
        for name in ("q", "qd") if "q" in f["states"] else ("s",):
            state += [float(v) for v in f["states"][name][-1].ravel()]
        def attr(name):
            v = f.attrs.get(name, b"")
            return v.decode() if isinstance(v, bytes) else str(v)
        trust, sus = attr("trust") or "-", attr("suspicions")
    return {"IAE": iae, "ISV": isv, "state": state, "wall": wall, "trust": trust, "suspicions": sus}


def limit(x1, x2, x3, ratio):
    """The h -> 0 limit of a sequence at steps h, h/r, h/r^2 and an estimate of its error.

    Monotone and contracting (the asymptotic regime of a first-order error): Richardson,
    L = x3 + (x3 - x2) / (r - 1), with the whole last difference as the estimate. Otherwise
    (a chattering quantity whose O(h) error changes sign, such as s at t_f while it slides,
    or a sequence not yet asymptotic): L = x3, with max(|x3 - x2|, |x2 - x1| / r) as the
    estimate."""
    d1, d2 = x2 - x1, x3 - x2
    if d1 * d2 > 0 and abs(d2) < abs(d1):
        return x3 + d2 / (ratio - 1.0), abs(d2)
    return x3, max(abs(d2), abs(d1) / ratio)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--settle", default=os.path.join(ROOT, "build", "settle"))
    ap.add_argument("--out", default=os.path.join(ROOT, "convergence"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--again", metavar="JSON", help="analyse the runs of an earlier matrix.json again, without simulating")
    ap.add_argument("--before", metavar="TREE", help="a checkout of settle before issue 12, built in TREE/build: its continuous runs too")
    a = ap.parse_args()
    a.before_settle = os.path.join(a.before, "build", "settle") if a.before else None
    steps = [1e-3, 3e-4, 1e-4] if a.quick else [1e-3, 1e-4, 1e-5]
    ratio = steps[0] / steps[1]
    os.makedirs(a.out, exist_ok=True)
    rows, records = [], []
    if a.again:  # the analysis again, on the runs of an earlier matrix.json
        with open(a.again) as f:
            raw = [(r["law"], r["variant"], r["scenario"], r["sets"], r["continuous"], r["sampled"], r["steps"], r.get("tight", r["continuous"]),
                    r.get("before")) for r in json.load(f)]
    else:
        raw = None
    with tempfile.TemporaryDirectory() as tmp:
        for k, (law, variant, scenario, sets) in enumerate(cases(a.quick)):
            if raw is not None:
                law, variant, scenario, sets, cont, seq, steps = raw[k][:7]
                ratio = steps[0] / steps[1]
                tight = raw[k][7] if len(raw[k]) > 7 else cont
                before = raw[k][8] if len(raw[k]) > 8 else None
            else:
                cont = run(a.settle, scenario, sets, "continuous", 0, tmp)
                # The continuous run's own error: its difference to a rerun 100x tighter.
                tight = run(a.settle, scenario, sets, "continuous", 0, tmp, tighter=100.0)
                seq = [run(a.settle, scenario, sets, "sampled", h, tmp) for h in steps]
                before = run(a.before_settle, scenario, sets, "continuous", 0, tmp, root=a.before) if a.before else None
            rec = {"law": law, "variant": variant, "scenario": scenario, "sets": sets, "continuous": cont, "sampled": seq, "steps": steps,
                   "tight": tight, "before": before}
            bad = [r for r in [cont, tight] + seq if "error" in r]
            if bad:
                rec["error"] = bad[0]["error"]
                rows.append((law, variant, "—", "—", "—", "—", "failed: " + bad[0]["error"], "", "", ""))
                records.append(rec)
                print(f"{law:22s} {variant:34s} failed: {bad[0]['error']}", flush=True)
                continue
            # The quantity furthest from its limit in units of its estimate decides; the
            # table shows it with its relative size.
            worst_units, worst = 0.0, ""
            rel = {"IAE": 0.0, "ISV": 0.0}
            for q in ("IAE", "ISV", "state"):
                big = max(abs(v) for v in cont[q])
                for i in range(len(cont[q])):
                    L, E = limit(seq[0][q][i], seq[1][q][i], seq[2][q][i], ratio)
                    if q in rel: L = max(L, 0.0)  # an integral of a square or a modulus
                    d = abs(cont[q][i] - L)
                    allowed = E + abs(cont[q][i] - tight[q][i]) + 1e-9 * max(1.0, abs(L))
                    if q in rel:  # relative to the joint's value, or to 1e-3 of the largest joint's for a joint at ~0
                        rel[q] = max(rel[q], d / max(abs(L), 1e-3 * big, 1e-300))
                    if d / allowed > worst_units:
                        worst_units = d / allowed
                        worst = f"{q}[{i + 1}]: {cont[q][i]:.7g} vs {L:.7g} ± {E:.2g}"
            worst_rel = max(rel.values())
            agree = worst_units <= 1.0
            rec.update({"agrees": agree, "worst_units": worst_units, "worst_rel": worst_rel, "worst": worst})
            records.append(rec)
            if before and "error" not in before:
                # Before issue 12: how far the old continuous run was from the sampled limit.
                big = max(abs(v) for v in cont["IAE"])
                bw = 0.0
                for i in range(len(cont["IAE"])):
                    L = max(0.0, limit(seq[0]["IAE"][i], seq[1]["IAE"][i], seq[2]["IAE"][i], ratio)[0])
                    bw = max(bw, abs(before["IAE"][i] - L) / max(L, 1e-3 * big, 1e-300))
                before_txt = f"{before['wall']:.2f} s, IAE off by {bw:.2g}"
            elif before:
                before_txt = "failed: " + before["error"]
            else:
                before_txt = "—"
            rows.append((law, variant, f"{cont['IAE'][0]:.6g}", f"{rel['IAE']:.2g}", f"{rel['ISV']:.2g}", worst,
                         "yes" if agree else f"**no** ({worst_units:.2g}x)", f"{cont['wall']:.2f}", before_txt,
                         "trusted" if cont["trust"] == "trusted" else cont["suspicions"].split(" (")[0]))
            print(f"{law:22s} {variant:34s} IAE {rel['IAE']:8.2g} ISV {rel['ISV']:8.2g}  {'agrees' if agree else 'DISAGREES'}  {worst}  [{cont['trust']}]", flush=True)
    head = ("| law | case | IAE (joint 1 / s) | IAE rel. diff | ISV rel. diff | furthest from its limit, in estimates (continuous vs limit ± estimate) | within the estimate | continuous wall [s] | before issue 12 | trust |\n"
            "|---|---|---|---|---|---|---|---|---|---|\n")
    md = head + "".join("| " + " | ".join(r) + " |\n" for r in rows)
    with open(os.path.join(a.out, "matrix.md"), "w") as f:
        f.write(md)
    with open(os.path.join(a.out, "matrix.json"), "w") as f:
        json.dump(records, f, indent=1)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
