#!/usr/bin/python3
"""Rank tuned controllers on their held-out cases against one reference.

    tools/fair_compare.py OUTDIR REFERENCE.h5 OTHER.h5 ...

Every record must come from a tuning file of the same recipe: the same validation cases, the
same objective parts and weights (checked). The reference is the first record's held-out
parts at its starting gains (for data/tuning/fair/: CFFOP-FNITSMC with Table 1's gains).
For each controller, at its starting and at its tuned gains:
    J_ref = mean over cases of sum_p w_p P_cp / P_cp(reference)
Writes OUTDIR/ranking.md and OUTDIR/ranking.csv (complete or absent) and prints the table.
"""
import csv
import io
import os
import sys

import numpy as np

from atomic_files import write_text
from tune_record import open_record, text


def die(msg):
    print(f"fair_compare.py: {msg}", file=sys.stderr)
    sys.exit(1)


def load(path):
    with open_record(path, die) as f:
        if "summary" not in f:
            die(f"{path}: no /summary (the run did not complete: status {text(f.attrs.get('status', '?'))})")
        v = f["summary/validation"]
        return {
            "name": text(f.attrs["tuning_name"]),
            "cases": [text(c) for c in v["cases"][:]],
            "parts": [text(p) for p in f["objective/parts"][:]],
            "weights": f["objective/weights"][:],
            "start": v["start"][:],
            "best": v["best"][:],
            "evaluations": len(f["evaluations/objective"]),
            "params": dict(zip([text(n) for n in f["params/name"][:]], f["best/x"][:])),
        }


def main():
    if len(sys.argv) < 4:
        die("usage: fair_compare.py OUTDIR REFERENCE.h5 OTHER.h5 ...")
    out = sys.argv[1]
    recs = [load(p) for p in sys.argv[2:]]
    ref = recs[0]
    for r in recs[1:]:
        for k in ("cases", "parts"):
            if r[k] != ref[k]:
                die(f"{r['name']}: its {k} differ from {ref['name']}'s: not the same recipe")
        if not np.array_equal(r["weights"], ref["weights"]):
            die(f"{r['name']}: its weights differ from {ref['name']}'s: not the same recipe")
    w = ref["weights"]
    base = ref["start"]  # cases x parts
    rows = []
    for r in recs:
        row = {"controller": r["name"], "evaluations": r["evaluations"]}
        for which in ("start", "best"):
            norm = r[which] / base
            row[f"J_{which}"] = float(np.mean((norm * w).sum(axis=1)))
            for p, name in enumerate(r["parts"]):
                row[f"{name}_{which}"] = float(np.mean(norm[:, p]))
        rows.append(row)
    rows.sort(key=lambda x: (np.isnan(x["J_best"]), x["J_best"]))
    cols = ["controller", "J_best", "J_start"] + [f"{p}_{w}" for p in ref["parts"] for w in ("best", "start")] + ["evaluations"]
    s = io.StringIO()
    wr = csv.writer(s)
    wr.writerow(["rank"] + cols)
    for i, r in enumerate(rows):
        wr.writerow([i + 1] + [r[c] for c in cols])
    md = [f"# Fair comparison on the held-out cases ({', '.join(ref['cases'])})", "",
          f"Every value is a mean over the held-out cases of the part divided by its value for {ref['name']} "
          "at its starting gains (the reference), so the reference's start is 1 per part and "
          f"J = {' + '.join(f'{x:g}·{p}' for x, p in zip(w, ref['parts']))}.", "",
          "| rank | controller | J tuned | J start | " + " | ".join(f"{p} tuned | {p} start" for p in ref["parts"]) + " | evaluations |",
          "|---|---|---|---|" + "---|---|" * len(ref["parts"]) + "---|"]
    for i, r in enumerate(rows):
        md.append(f"| {i + 1} | {r['controller']} | {r['J_best']:.4f} | {r['J_start']:.4f} | "
                  + " | ".join(f"{r[p + '_best']:.4f} | {r[p + '_start']:.4f}" for p in ref["parts"])
                  + f" | {r['evaluations']} |")
    md.append("")
    md.append("Tuned gains:")
    md.append("")
    for r in recs:
        md.append(f"- {r['name']}: " + ", ".join(f"{k} = {v:.4g}" for k, v in r["params"].items()))
    text_md = "\n".join(md) + "\n"
    try:
        os.makedirs(out, exist_ok=True)
        write_text(os.path.join(out, "ranking.csv"), s.getvalue())
        write_text(os.path.join(out, "ranking.md"), text_md)
    except OSError as e:
        die(f"{out}: cannot write the ranking ({e.strerror or e})")
    print(text_md, end="")
    print(f"wrote {os.path.join(out, 'ranking.md')}")
    print(f"wrote {os.path.join(out, 'ranking.csv')}")


if __name__ == "__main__":
    main()
