#!/usr/bin/env bash
# The study behind the README's "Where each filter wins and loses": three `imfphd sweep`s, 200 runs
# per point, the five Gaussian-mixture filters. Writes out/study/<name>/ and copies the figures the
# README and docs/study.md show into docs/figures/study/. About 3 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
imfphd=build/release/imfphd
filters=gmphd-nominal,gmphd-matched,imf-gmphd,imf-gmphd-joint,mixture-gmphd
common=(--runs 200 --seed 1 --filters "$filters")
"$imfphd" sweep --scenario paper --vary clutter.rate=5,10,20,50,100,200 "${common[@]}" --out out/study/paper-clutter
"$imfphd" sweep --scenario paper --vary 'noise[2].w=0.05,0.1,0.2,0.3,0.5' --vary 'noise[2].R*=0.25,1,4,25,100' \
  "${common[@]}" --out out/study/paper-outlier
"$imfphd" sweep --scenario dense --vary clutter.rate=15,30,60,120,240 "${common[@]}" --out out/study/dense-clutter
mkdir -p docs/figures/study
for f in ospa gospa cardinality_error; do
  cp out/study/paper-clutter/figures/$f.png docs/figures/study/paper-clutter-$f.png
  cp out/study/dense-clutter/figures/$f.png docs/figures/study/dense-clutter-$f.png
done
for f in best relative_imf-gmphd relative_imf-gmphd-joint relative_gmphd-matched; do
  cp out/study/paper-outlier/figures/$f.png docs/figures/study/paper-outlier-$f.png
done
