#!/usr/bin/env bash
# The fair comparison of the Case 1 controllers (docs/tuning.md): tune every controller of
# data/tuning/fair/ with the same cases, objective, algorithm and budget, then rank them on the
# held-out cases against one reference (the Table 1 CFFOP-FNITSMC gains).
#   tools/fair_compare.sh OUTDIR     (settle from build/, or $SETTLE)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:?usage: tools/fair_compare.sh OUTDIR}"
settle="${SETTLE:-$here/build/settle}"
mkdir -p "$out"
records=()
for f in cffop_fnitsmc cffop_fnitsmc_nn cffop_fnitsmc_nn_aso afnitsmc anftsmc; do
  echo "fair_compare: tuning $f"
  "$settle" tune "$here/data/tuning/fair/$f.toml" -o "$out/$f.h5"
  records+=("$out/$f.h5")
done
/usr/bin/python3 "$here/tools/fair_compare.py" "$out" "${records[@]}"
