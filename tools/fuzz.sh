#!/usr/bin/env bash
# libFuzzer on the scenario loader for a bounded time (default 60 s), from the committed seed
# corpus (fuzz/corpus/scenario). A crash leaves its input in build-fuzz/ and fails the run;
# add that input to tests/bad_input/ as a regression case once fixed.
#   tools/fuzz.sh [seconds] [target]   target: fuzz_scenario (default) or fuzz_hdf5
# fuzz_hdf5 is not run by CI: it finds defects inside HDF5 1.10.8 itself (see
# fuzz/hdf5_library_crashes/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
target="${2:-fuzz_scenario}"
tools/setup.sh
CXX=clang++ CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSETTLE_FUZZ=ON \
  -DSETTLE_BUILD_TESTS=OFF -DSETTLE_BUILD_BENCH=OFF > build-fuzz.log 2>&1 || { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz -j2 --target "$target" >> build-fuzz.log 2>&1 || { tail -50 build-fuzz.log; exit 1; }
case "$target" in
  fuzz_scenario) seeds=fuzz/corpus/scenario; extra=(-max_len=8192) ;;
  fuzz_hdf5) seeds=fuzz/corpus/hdf5; extra=() ;;
  *) echo "fuzz.sh: unknown target $target" >&2; exit 2 ;;
esac
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd build-fuzz
"./fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  "${extra[@]}" "$work" "../$seeds"
