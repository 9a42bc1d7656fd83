#!/usr/bin/env bash
# Set everything up, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cd build
ctest -j2 --output-on-failure --timeout 900
