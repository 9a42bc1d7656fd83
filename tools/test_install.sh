#!/bin/bash
# Install settle to a scratch prefix and use it from there, as a user without the source tree
# would (ctest runs this: tests/CMakeLists.txt):
#   - cmake --install into PREFIX; the example plugin built against PREFIX's CMake package;
#   - PREFIX/bin/settle, run from an unrelated directory with a clean environment (no
#     SETTLE_DATA_DIR, no PATH entry of the build), simulates, verifies and tunes the plugin
#     and runs `settle reproduce --quick`;
#   - every report validates, and every input the reproduction read came from PREFIX.
# Usage: tools/test_install.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
tmp=$(mktemp -d /tmp/settle_install.XXXXXX)
# On a failure, show the tails of what the steps wrote before the scratch prefix goes.
trap 'rc=$?; if [ $rc -ne 0 ]; then for f in "$tmp"/*.log "$tmp"/work/*.txt; do [ -f "$f" ] && { echo "== $f"; tail -20 "$f"; }; done; fi; rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" > "$tmp/install.log"
share=$prefix/share/settle
ex=$share/examples/computed_torque
cmake -S "$ex" -B "$tmp/ct" -DCMAKE_PREFIX_PATH="$prefix" > "$tmp/ct.log" 2>&1 || { cat "$tmp/ct.log"; exit 1; }
cmake --build "$tmp/ct" -j2 >> "$tmp/ct.log" 2>&1 || { cat "$tmp/ct.log"; exit 1; }

mkdir "$tmp/work"
cd "$tmp/work"
cp "$ex"/*.toml "$tmp/ct/libcomputed_torque.so" .
run() { env -i HOME="$tmp" PATH=/usr/bin:/bin LANG=C.UTF-8 "$prefix/bin/settle" "$@"; }
run simulate --plugin ./libcomputed_torque.so computed_torque.toml --t-final 2 -o ct.h5 > sim.txt
grep -q "controller plugin:computed_torque" sim.txt
run verify --plugin ./libcomputed_torque.so ct.h5 -q --report-dir rep > verify.txt
run tune --plugin ./libcomputed_torque.so computed_torque_tune.toml -o ct_tune.h5 -q --no-figures > tune.txt
test -s ct_tune.best.toml
run reproduce --quick -q --out repro > reproduce.txt
# The Python module from the prefix, with the example plugin and the notebook-style example.
env -i HOME="$tmp" PATH=/usr/bin:/bin PYTHONPATH="$prefix/lib/python3/dist-packages" MPLBACKEND=Agg /usr/bin/python3 - \
  "$prefix" "$tmp/work/libcomputed_torque.so" <<'PY'
import sys, settle
prefix, lib = sys.argv[1], sys.argv[2]
assert settle.__file__.startswith(prefix), settle.__file__
r = settle.simulate("computed_torque.toml", t_final=0.5, plugins=[lib])
assert r["summary"]["ok"] and r["scenario"]["controller"] == "plugin:computed_torque", r["summary"]
PY
env -i HOME="$tmp" PATH=/usr/bin:/bin PYTHONPATH="$prefix/lib/python3/dist-packages" MPLBACKEND=Agg \
  /usr/bin/python3 "$share/examples/python/notebook.py" notebook.png > /dev/null
test -s notebook.png
# Without its share/ beside it, the executable says so in one line instead of reading a source tree.
mkdir -p "$tmp/lonely/bin" && cp "$prefix/bin/settle" "$tmp/lonely/bin/"
if env -i PATH=/usr/bin:/bin "$tmp/lonely/bin/settle" reproduce --quick -q --out lonely > lonely.txt 2>&1; then
  echo "a settle without its shipped files ran"; exit 1
fi
grep -q "cannot find settle's shipped files" lonely.txt || { cat lonely.txt; exit 1; }
/usr/bin/python3 - "$prefix" "$tmp/work" <<'PY'
import json, pathlib, sys
import jsonschema
prefix, work = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
validator = jsonschema.Draft202012Validator(json.loads((prefix / "share/settle/verify/report.schema.json").read_text()))
reports = [work / "rep/report.json"] + sorted((work / "repro").rglob("report.json"))
assert len(reports) == 28, len(reports)
bad = [f"{r}: {e.message}" for r in reports for e in validator.iter_errors(json.loads(r.read_text()))]
assert not bad, "\n".join(bad)
for r in reports[1:]:
    path = json.loads(r.read_text())["input"]["path"]
    assert path.startswith(str(prefix / "share/settle/data/scenarios")), (r, path)
assert json.loads(reports[0].read_text())["input"]["controller"] == "plugin:computed_torque"
pngs = list((work / "repro").rglob("*.png"))
assert pngs, "reproduce rendered no figure with the installed scripts"
print(f"installed settle: {len(reports)} valid reports, {len(pngs)} figures, every input from {prefix}")
PY
echo "install test passed"
