#!/usr/bin/env bash
# Runs the `full` benchmark suite (under 10 minutes on 2 cores with lavapipe) into
# out/bench/full and regenerates docs/results.md and the figures in docs/results/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
exec cargo run --release -- bench --suite full --out out/bench/full --write-docs docs "$@"
