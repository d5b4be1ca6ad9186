#!/usr/bin/env bash
# Installs what is needed, builds, and runs the main job on the embedded paper scenario:
# one simulated run tracked by every Gaussian-mixture filter and scored by OSPA.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
bin=build/release/imfphd
out=${1:-out/paper}
mkdir -p "$out"
"$bin" simulate --scenario paper --seed 7 --run 0 --out "$out"
for filter in gmphd-nominal gmphd-matched imf-gmphd mixture-gmphd; do
  "$bin" track --meas "$out/meas.csv" --scenario paper --filter "$filter" --out "$out/est-$filter.csv"
  echo "== $filter"
  "$bin" eval --truth "$out/truth.csv" --est "$out/est-$filter.csv" --c 20 --p 1
done
