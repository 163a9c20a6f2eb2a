#!/usr/bin/env bash
# Sets up and builds hrad (tools/setup.sh), then runs the default test suite.
# Tests labelled "external" (Blender) and "slow" are excluded; run them with
#   ctest --test-dir build -L external
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
ctest --test-dir "${HRAD_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)" -LE "external|slow" "$@"
