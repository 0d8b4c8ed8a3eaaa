#!/usr/bin/env bash
# The whole test suite, as CI runs it: formatting, then the release build with every test
# (unit, CLI end-to-end, interop with Blender / glTF validator / three.js, browser), then the
# ASan + UBSan build with the unit and CLI tests. Run scripts/install-deps.sh first.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/check-format.sh
cmake --workflow --preset release
cmake --workflow --preset asan
echo "test.sh: all test runs passed"
