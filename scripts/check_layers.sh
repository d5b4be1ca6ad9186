#!/usr/bin/env bash
# Checks the library's folder rules (docs/ARCHITECTURE.md): each area's headers and sources include
# only the areas below it. Prints every include that breaks a rule and exits 1; 0 when none does.
#   scripts/check_layers.sh [SOURCE_DIR]
set -euo pipefail
root=${1:-"$(dirname "$0")/.."}
cd "$root"

# area: the areas it may include (itself always allowed).
declare -A allowed=(
  [core]=""
  [gaussian]="core"
  [models]="core gaussian"
  [spatial]="core"
  [reduction]="core gaussian models spatial"
  [filters]="core gaussian models spatial reduction"
  [metrics]="core"
  [sim]="core gaussian models"
  [noise]="core gaussian models sim"
  [io]="core gaussian models sim noise"
  [experiment]="core gaussian models spatial reduction filters metrics sim noise io"
)

status=0
for dir in include/imfphd/* src/*; do
  [[ -d $dir ]] || continue
  area=${dir##*/}
  if [[ ! -v allowed[$area] ]]; then
    echo "check_layers: $dir: the folder '$area' has no rule (add it to scripts/check_layers.sh and docs/ARCHITECTURE.md)"
    status=1
    continue
  fi
  while IFS=: read -r file line text; do
    used=$(sed -E 's/.*#include "imfphd\/([a-z_]+)\/.*/\1/' <<<"$text")
    [[ $used == "$area" ]] && continue
    if [[ " ${allowed[$area]} " != *" $used "* ]]; then
      echo "check_layers: $file:$line: $area may not include $used (${text#*#include })"
      status=1
    fi
  done < <(grep -rnE '^#include "imfphd/[a-z_]+/' "$dir" || true)
done

((status == 0)) && echo "check_layers: every include follows the folder rules"
exit $status
