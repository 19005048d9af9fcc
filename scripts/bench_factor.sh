#!/usr/bin/env bash
# Runs `burnish bench factor` (every analytic BRDF and Poulin–Fournier: error against map
# size 8²–128², factorization time, GPU time per pixel factored vs direct on a 128² sphere)
# into out/bench/factor and rewrites the factor section of docs/results.md and
# docs/results/factor_error.png. Extra arguments go to the command (e.g. --sizes 8,16,32).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
exec cargo run --release -- bench factor --out out/bench/factor --write-docs docs "$@"
