#!/usr/bin/env bash
# What the prediction is worth to each feed-forward controller: tools/compare_modes.sh (follow
# against intent, and follow against preview) run once per predictor with the same config,
# predictor set to float (the shipped network, behind its guard), constant_velocity and oracle
# (the simulated leader's true future intent: the most any prediction could give). Writes
# OUT/<mode>_<predictor>/ (compare_modes.sh's output) and OUT/table.md: per mode and predictor,
# the change against follow of the RMS force, the planar force and the human's positive work,
# the lag, and the faulted runs, for the motion model's tasks and the recorded leaders.
#
# Usage: tools/compare_predictors.sh --out DIR [--config FILE] [--modes "intent preview"]
#          [--predictors "float constant_velocity oracle"] [--leader-trials "f1.csv ..."]
#          [--tasks "..."] [--seeds "..."] [--jobs 2] [--tandem BIN] [--table-only]
set -euo pipefail
cd "$(dirname "$0")/.."
out="" config=config/sim.yaml modes="intent preview" predictors="float constant_velocity oracle"
pass=() table_only=0
while (( $# )); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --modes) modes=$2; shift 2 ;;
    --predictors) predictors=$2; shift 2 ;;
    --leader-trials|--tasks|--seeds|--jobs|--tandem) pass+=("$1" "$2"); shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "compare_predictors.sh: unknown argument '$1' (--out --config --modes --predictors --leader-trials --tasks --seeds --jobs --tandem --table-only)" >&2; exit 2 ;;
  esac
done
[[ -n $out ]] || { echo "compare_predictors.sh: --out DIR is required" >&2; exit 2; }
[[ -f $config ]] || { echo "compare_predictors.sh: config '$config' not found" >&2; exit 2; }
grep -qE '^  predictor: ' "$config" || { echo "compare_predictors.sh: $config: no 'model.predictor' line (two-space indented) to replace" >&2; exit 2; }
for m in $modes; do
  [[ $m == intent || $m == preview ]] || { echo "compare_predictors.sh: --modes: expected intent and/or preview, got '$m'" >&2; exit 2; }
done
for p in $predictors; do
  case $p in float|fixed|constant_velocity|poly8|oracle) ;;
    *) echo "compare_predictors.sh: --predictors: expected float, fixed, constant_velocity, poly8 or oracle, got '$p'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
for p in $predictors; do
  sed -E "s/^  predictor: [a-z_0-9]+/  predictor: $p/" "$config" > "$out/config_$p.yaml"
  for m in $modes; do
    args=(--mode "$m" --out "$out/${m}_$p" --config "$out/config_$p.yaml" "${pass[@]}")
    (( table_only )) && args+=(--table-only)
    tools/compare_modes.sh "${args[@]}" > "$out/${m}_$p.log" 2>&1 || {
      echo "compare_predictors.sh: compare_modes.sh $m with $p failed, see $out/${m}_$p.log" >&2; exit 1; }
  done
done
# The bold rows of each summary.md: first table (runs, faulted, RMS force), second (planar force,
# positive work, lag).
python3 - "$out" "$modes" "$predictors" > "$out/table.md" <<'PY'
import re, sys
out, modes, preds = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
print("| mode | predictor | leaders | runs | faulted (follow / mode) | RMS force vs follow | planar force vs follow | positive work vs follow | lag follow s | lag mode s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for m in modes:
    for p in preds:
        rows = {}
        for line in open(f"{out}/{m}_{p}/summary.md"):
            g = re.match(r"\| \*\*all (.*?)\*\* \| (.*) \|$", line.strip())
            if g:
                rows.setdefault(g.group(1), []).append([c.strip() for c in g.group(2).split("|")])
        for group, (first, second) in rows.items():
            rms = first[4].split(" (")[0]
            print(f"| {m} | {p} | {group} | {first[0]} | {first[1]} | {rms} | {second[3]} | {second[8]} | {second[9]} | {second[10]} |")
PY
cat "$out/table.md"
