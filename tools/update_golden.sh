#!/bin/bash
# Rewrite the golden numbers that tests/test_golden.cpp and tests/test_reproduce.cpp hold the
# tool to: the metric rows `settle simulate` prints for every shipped scenario (and the Case 1
# baselines), and the tables of `settle reproduce --quick`. Run it only for a change that is
# meant to move printed numbers, and say in the commit and the issue note which moved and why.
# Usage: tools/update_golden.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build}/settle
out=tests/golden
{
  echo "# scenario<TAB>--set overrides (space-separated)<TAB>the metric rows settle simulate prints, joined by the unit separator 0x1f (tools/update_golden.sh)"
  while IFS=$'\t' read -r scen sets; do
    args=()
    for s in $sets; do args+=(--set "$s"); done
    rows=$("$bin" simulate "data/scenarios/$scen.toml" "${args[@]}" < /dev/null | grep -E '^(IAE|ITAE|ISV|peak|time saturated|integral)' | paste -sd$'\x1f')
    printf '%s\t%s\t%s\n' "$scen" "$sets" "$rows"
  done < "$out/shipped_runs.tsv"
} > "$out/shipped_metrics.tsv"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" reproduce --quick -q --no-figures --out "$tmp/r" > /dev/null
cp "$tmp"/r/tables/*.csv "$out/reproduce_quick/"
echo "wrote $out/shipped_metrics.tsv and $out/reproduce_quick/*.csv"
