#!/usr/bin/env bash
# Renders the built-in default scene (one sphere per BRDF) to out/default.exr and out/default.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
exec cargo run --release -- "$@"
