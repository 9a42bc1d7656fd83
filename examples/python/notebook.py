#!/usr/bin/python3
"""A notebook-style use of the Python module: simulate Case 1 of the paper under two
controllers and plot the tracking error and the applied torque, without any file in between.

    PYTHONPATH=build/python python3 examples/python/notebook.py [OUT.png]
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import settle

here = pathlib.Path(__file__).resolve().parent
# The source tree and an installed PREFIX/share/settle both hold examples/ beside data/.
case1 = str(here.parents[1] / "data/scenarios/paper_case1.toml")
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "notebook.png")

runs = {kind: settle.simulate(case1, set={"controller.kind": kind}, t_final=5.0) for kind in ("cffop_fnitsmc", "afnitsmc")}

fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
for kind, r in runs.items():
    ax[0].plot(r["t"], r["signals"]["e1"][:, 0], label=f"{kind}: IAE {r['metrics']['iae'][0]:.4f} rad s")
    ax[1].plot(r["t"], r["signals"]["tau_m"][:, 0], label=kind)
ax[0].set_ylabel("e1, joint 1 [rad]")
ax[1].set_ylabel("τ_m, joint 1 [N m]")
ax[1].set_xlabel("t [s]")
ax[0].legend()
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"wrote {out}")
