#!/usr/bin/env bash
# libFuzzer on one of settle's readers for a bounded time (default 60 s), from the committed
# seed corpus. A crash leaves its input in build-fuzz/ and fails the run; once fixed, add that
# input as a regression case: tests/bad_input/ for a scenario, tests/hdf5_regressions/ for
# an HDF5 file.
#   tools/fuzz.sh [seconds] [target]
#   target: fuzz_scenario (the scenario loader; default), fuzz_hdf5 (the run-file, tuning-record
#   and campaign-file readers), fuzz_campaign, fuzz_tuning (the campaign and tuning file loaders)
#   or fuzz_urdf (a scenario's URDF). CI runs each.
# The mutation seed is fixed (SETTLE_FUZZ_SEED, default 1) so that a CI run is repeatable;
# set another to explore further by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
target="${2:-fuzz_scenario}"
tools/setup.sh
CXX=clang++ CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSETTLE_FUZZ=ON -DSETTLE_BUILD_PYTHON=OFF \
  -DSETTLE_BUILD_TESTS=OFF -DSETTLE_BUILD_BENCH=OFF > build-fuzz.log 2>&1 || { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz -j2 --target "$target" >> build-fuzz.log 2>&1 || { tail -50 build-fuzz.log; exit 1; }
case "$target" in
  fuzz_scenario) seeds=fuzz/corpus/scenario; extra=(-max_len=8192) ;;
  fuzz_hdf5) seeds=fuzz/corpus/hdf5; extra=() ;;
  fuzz_campaign) seeds=fuzz/corpus/campaign; extra=(-max_len=8192) ;;
  fuzz_tuning) seeds=fuzz/corpus/tuning; extra=(-max_len=8192) ;;
  fuzz_urdf) seeds=fuzz/corpus/urdf; extra=(-max_len=16384) ;;
  *) echo "fuzz.sh: unknown target $target" >&2; exit 2 ;;
esac
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd build-fuzz
# libhdf5's own leaks on damaged files are suppressed (fuzz/lsan.supp says why).
LSAN_OPTIONS="suppressions=$PWD/../fuzz/lsan.supp:print_suppressions=0" \
  "./fuzz/$target" -seed="${SETTLE_FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  "${extra[@]}" "$work" "../$seeds"
