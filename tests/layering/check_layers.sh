#!/usr/bin/env bash
# Module dependencies point down only (docs/architecture.md, README layout table): every
# `#include "folder/..."` of a module's sources must name a folder that module may use.
#
#   model, estimator, hal           -> themselves only (Eigen and the standard library below)
#   hal/canopen, socketcan, ctl_socket -> hal
#   hal/sim                         -> hal, hal/canopen, model, estimator (never control/)
#   control                         -> model, estimator, hal
#   app                             -> control, model, estimator, hal and its real backends
#   app/sim                         -> app, hal/sim and tools/data (the firmware with the simulation)
#   (tools/ and tests/ are not modules of the firmware and are not checked)
#
# KNOWN lists the arrows that still run the wrong way, one "file -> folder" per line, each with
# the issue that removes it. The check fails on any arrow not listed AND on a listed arrow that
# no longer exists, so the list is always the true debt, never a stale excuse.
#
# With BUILD_DIR it also reads what the production binary `tandem` is linked from (CMake's
# link line) and treats "tandem links <library>" for the simulation and offline-tool libraries
# the same way.
#
# usage: tests/layering/check_layers.sh [SOURCE_DIR [BUILD_DIR]]
set -euo pipefail
cd "${1:-$(dirname "$0")/../..}"
build=${2:-}

declare -A ALLOWED=(
  [model]="model"
  [estimator]="estimator"
  [hal]="hal"
  [hal/canopen]="hal hal/canopen"
  [hal/socketcan]="hal hal/socketcan"
  [hal/ctl_socket]="hal hal/ctl_socket"
  [hal/sim]="hal hal/canopen hal/sim model estimator"
  [control]="control model estimator hal"
  [app]="app control model estimator hal hal/canopen hal/socketcan hal/ctl_socket"
  [app/sim]="app/sim app control model estimator hal hal/canopen hal/socketcan hal/ctl_socket hal/sim tools/data"
)

# None left: the socketcan backend's simulated arms moved to tandem-sim (app/sim/socketcan_sim_arms.*,
# issue 12), so the production binary links no simulation code at all. A new arrow goes here
# only with the issue that removes it.
KNOWN=""

found=""
for module in "${!ALLOWED[@]}"; do
  # A folder's own files only: hal's backends are modules of their own.
  for f in "$module"/*.cpp "$module"/*.hpp; do
    [[ -e $f ]] || continue
    while IFS= read -r inc; do
      dir=${inc%/*}
      [[ $dir == "$inc" ]] && continue  # a file of the same folder, included by bare name
      ok=0
      for a in ${ALLOWED[$module]}; do [[ $dir == "$a" ]] && ok=1; done
      ((ok)) || found+="$f -> $dir"$'\n'
    done < <(sed -n 's/^#include "\([^"]*\)".*/\1/p' "$f")
  done
done
if [[ -n $build ]]; then
  link=$build/CMakeFiles/tandem.dir/link.txt
  [[ -f $link ]] || { echo "check_layers: $link: not found (build the tandem target first)" >&2; exit 2; }
  for lib in $(tr ' ' '\n' < "$link" | sed -n 's|.*lib\(tandem_[a-z_]*\)\.a$|\1|p'); do
    case $lib in tandem_sim | tandem_data | tandem_train) found+="tandem links $lib"$'\n' ;; esac
  done
fi
found=$(printf '%s' "$found" | sort -u)
known=$(printf '%s\n' "$KNOWN" | { if [[ -n $build ]]; then cat; else grep -v '^tandem links'; fi; } | sort -u)

status=0
new=$(comm -23 <(printf '%s\n' "$found") <(printf '%s\n' "$known") | sed '/^$/d')
gone=$(comm -13 <(printf '%s\n' "$found") <(printf '%s\n' "$known") | sed '/^$/d')
if [[ -n $new ]]; then
  echo "check_layers: dependencies that point up or sideways (not allowed, not known):" >&2
  printf '%s\n' "$new" | sed 's/^/  /' >&2
  status=1
fi
if [[ -n $gone ]]; then
  echo "check_layers: known arrows that no longer exist: remove them from KNOWN in $0:" >&2
  printf '%s\n' "$gone" | sed 's/^/  /' >&2
  status=1
fi
((status)) || echo "check_layers: $(printf '%s\n' "$found" | sed '/^$/d' | wc -l) known arrows, no new ones"
exit $status
