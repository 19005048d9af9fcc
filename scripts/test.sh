#!/usr/bin/env bash
# Runs the whole test suite on lavapipe (or the device named by BURNISH_DEVICE),
# with the Vulkan validation layer on: any validation message fails the test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
# Optimized test builds: the f64 references and statistical tests want them.
exec cargo test --release "$@"
