#!/usr/bin/env bash
# Installs what is needed, builds, and runs the main job: the paper's 200-run Monte Carlo
# comparison on the embedded paper scenario, with the Gaussian-mixture filters (add smc-phd to
# --filters for the particle baseline; it costs minutes, not seconds). Extra arguments are
# passed to `imfphd run` (for example --runs 20 or --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
exec build/release/imfphd run --scenario paper --runs 200 \
  --filters gmphd-nominal,gmphd-matched,imf-gmphd,imf-gmphd-joint,mixture-gmphd --out out/paper "$@"
