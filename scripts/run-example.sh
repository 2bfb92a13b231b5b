#!/usr/bin/env bash
# Installs what is missing, builds boundcheck and runs the main job on the
# bundled example plant.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target boundcheck
./build/boundcheck certify reports/plants/example-certified.toml --out out/example-certified
