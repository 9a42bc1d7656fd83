#!/usr/bin/python3
"""The Python module `settle` under Debian's python3 (ctest python.Module).

    PYTHONPATH=BUILD/python tests/test_python.py SOURCE_DIR BUILD_DIR

Each check compares against an independent truth or the command line, and fails loudly.
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import threading

import jsonschema
import numpy as np

import settle

src, build = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2]).resolve()
case1 = str(src / "data/scenarios/paper_case1.toml")
case2 = str(src / "data/scenarios/paper_case2_aso.toml")
cli = str(build / "settle")
plugin = str(build / "tests/libcomputed_torque.so")
checks = 0


def check(cond, what):
    global checks
    if not cond:
        raise SystemExit(f"FAILED: {what}")
    checks += 1


# The registry: the same controllers as the scenario schema's choices.
names = [c["name"] for c in settle.controllers()]
check(names[:2] == ["none", "cffop_fnitsmc"] and "anftsmc" in names, f"controllers() {names}")
check(all(p["key"].startswith("controller.") for c in settle.controllers() for p in c["params"]), "param keys")

# load_scenario validates, and returns the resolved scenario.
sc = settle.load_scenario(case1, set={"controller.a3": [20, 20], "solver.t_final": 2})
check(sc["controller"] == "cffop_fnitsmc" and sc["joints"] == 2, f"load_scenario {sc['controller']}")
check("a3 = [ 20.0, 20.0 ]" in sc["resolved_toml"], "set reached the resolved scenario")

# simulate: arrays of the right shapes, and the metrics agree with an independent quadrature
# of the recorded rows (trapezoid of |e1| at 1 kHz against the error-controlled IAE).
r = settle.simulate(case1, t_final=2.0)
t, e1 = r["t"], r["signals"]["e1"]
check(r["summary"]["status"] == "ok" and r["summary"]["ok"], r["summary"]["message"])
check(t.ndim == 1 and e1.shape == (t.size, 2) and r["states"]["q"].shape == (t.size, 2), "shapes")
check(np.all(np.diff(t) >= 0) and t[0] == 0.0 and abs(t[-1] - 2.0) < 1e-12, "time axis")
iae_rows = np.trapz(np.abs(e1), t, axis=0)
check(np.allclose(iae_rows, r["metrics"]["iae"], rtol=2e-3), f"IAE {iae_rows} vs {r['metrics']['iae']}")
check(r["units"]["tau_m"] == "N m", "units")
check(any(e["kind"] == "theta1" for e in r["events"]), "events")

# The command line prints the same run's metrics (same library, same digits).
out = subprocess.run([cli, "simulate", case1, "--t-final", "2"], capture_output=True, text=True, check=True).stdout
iae_line = next(l for l in out.splitlines() if l.startswith("IAE"))
check([float(x) for x in iae_line.split()[-2:]] == [float(f"{v:.9g}") for v in r["metrics"]["iae"]], iae_line)

# Case 2's network weights keep their (l x n) shape per row.
r2 = settle.simulate(case2, t_final=0.05, output_rate=1000.0)
check(r2["states"]["W_hat"].shape == (r2["t"].size, 21, 2), f"W_hat {r2['states']['W_hat'].shape}")

# Bad input: settle.InputError (a ValueError) with the command line's one line.
for args, kw in [((case1,), {"set": {"controller.a33": 1}}), ((case1,), {"set": ["plant.g=-1"]}),
                 ((str(src / "tests/bad_input/empty_file.toml"),), {})]:
    try:
        settle.simulate(*args, **kw)
        check(False, f"no error for {kw}")
    except settle.InputError as e:
        sets = sum([["--set", s] for s in (kw.get("set") if isinstance(kw.get("set"), list) else
                                          [f"{k}={v}" for k, v in (kw.get("set") or {}).items()])], [])
        err = subprocess.run([cli, "simulate", *args, *sets], capture_output=True, text=True).stderr.strip()
        check(isinstance(e, ValueError) and err == "settle: " + str(e), f"{e!s} vs {err}")

# The GIL is released while the integrator runs: Python keeps running beside it.
ticks = []
worker = threading.Thread(target=lambda: settle.simulate(case1, t_final=3.0, output_rate=0.0))
worker.start()
while worker.is_alive():
    ticks.append(1)
    threading.Event().wait(0.001)
worker.join()
check(len(ticks) > 5, f"the main thread ran {len(ticks)} times beside a simulation")

# verify returns the report; it is valid against the report schema.
rep = settle.verify(str(src / "data/scenarios/approach_fig3.toml"))
schema = json.loads((src / "verify/report.schema.json").read_text())
errors = list(jsonschema.Draft202012Validator(schema).iter_errors(rep))
check(not errors, f"report schema: {[e.message for e in errors][:3]}")
check(rep["input"]["controller"] == "approach_law" and len(rep["checks"]) > 5, "verify report")

# Plugins: only with consent, given as plugins=[...] (as --plugin).
with tempfile.TemporaryDirectory() as d:
    scen = pathlib.Path(d) / "ct.toml"
    scen.write_text(f'[controller]\nkind = "plugin"\nplugin = "{plugin}"\n[solver]\nt_final = 0.5\n')
    try:
        settle.simulate(str(scen))
        check(False, "a plugin loaded without consent")
    except settle.InputError as e:
        check("refusing to load" in str(e), str(e))
        # The way out as Python spells it, not the command line's flag.
        check(f'plugins=["{os.path.realpath(plugin)}"]' in str(e) and "--plugin" not in str(e), str(e))
    rp = settle.simulate(str(scen), plugins=[plugin])
    check(rp["scenario"]["controller"] == "plugin:computed_torque" and rp["summary"]["ok"], rp["summary"]["message"])
    check(rp["signals"]["e"].shape == (rp["t"].size, 2), "plugin signals")

print(f"python module: {checks} checks passed")
