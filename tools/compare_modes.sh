#!/usr/bin/env bash
# Closed-loop comparison of the control modes: every (task, seed) of the motion model and every
# recorded leader trial, run in follow and in intent mode with the same config, whole tasks.
# Writes OUT/runs/*.json (each run's --summary-json), OUT/runs.csv (one row per run) and
# OUT/summary.md (per task: faults, RMS interaction force per mode and intent's change).
#
# Usage: tools/compare_modes.sh [--out DIR] [--config FILE] [--tasks "a b ..."] [--seeds "1 2 ..."]
#                               [--leader-trials "f1.csv f2.csv ..."] [--jobs 2] [--tandem BIN]
#                               [--table-only]   (rebuild runs.csv and summary.md from OUT/runs)
# Defaults: all twelve tasks x seeds 1-4 (48 runs per mode), no recorded leaders, 2 jobs.
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/compare config=config/sim.yaml jobs=2 tandem=build/release/bin/tandem-sim
tasks="lateral_left lateral_right forward backward rotate_ccw rotate_cw hallway_left hallway_right lift_forward lift_lateral open_short open_long"
seeds="1 2 3 4"
trials="" table_only=0
while (( $# )); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --leader-trials) trials=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --tandem) tandem=$2; shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "compare_modes.sh: unknown argument '$1' (--out --config --tasks --seeds --leader-trials --jobs --tandem)" >&2; exit 2 ;;
  esac
done
[[ -x $tandem ]] || { echo "compare_modes.sh: $tandem not built (cmake --build --preset release --target tandem-sim)" >&2; exit 2; }
[[ -f $config ]] || { echo "compare_modes.sh: config '$config' not found" >&2; exit 2; }
for f in $trials; do [[ -f $f ]] || { echo "compare_modes.sh: leader trial '$f' not found" >&2; exit 2; }; done
mkdir -p "$out/runs"
if [[ $table_only == 0 ]]; then
jobs_file=$out/jobs.txt; : > "$jobs_file"
for mode in follow intent; do
  for t in $tasks; do
    for s in $seeds; do echo "$mode task $t $s" >> "$jobs_file"; done
  done
  for f in $trials; do echo "$mode trial $f 1" >> "$jobs_file"; done
done
run_one() {
  local mode=$1 kind=$2 what=$3 seed=$4 name extra=()
  if [[ $kind == task ]]; then
    name=${what}_s${seed}
    extra=(--task "$what" --seed "$seed")
  else
    name=trial_$(basename "$what" .csv)
    extra=(--leader-trial "$what")
  fi
  local json=$out/runs/${name}_${mode}.json
  if ! "$tandem" run --config "$config" --mode "$mode" --duration plan "${extra[@]}" --quiet \
      --summary-json "$json" > "$out/runs/${name}_${mode}.log" 2>&1; then
    # A faulted run still writes its summary; a run that could not start leaves none.
    [[ -s $json ]] || { echo "compare_modes.sh: $name $mode did not run, see $out/runs/${name}_${mode}.log" >&2; return 1; }
  fi
}
export -f run_one; export out config tandem
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ < "$jobs_file"
fi

# One CSV row per run, read from the summary JSON (one key per line, written by app/summary.cpp).
field() { grep -m1 "\"$2\":" "$1" | sed -E 's/^[^:]*: *//; s/,$//; s/"//g'; }
csv=$out/runs.csv
echo "name,mode,faults,rms_force_n,rms_base_err_mps,goal_error_m,intent_ticks,running_ticks" > "$csv"
for json in "$out"/runs/*.json; do
  b=$(basename "$json" .json); mode=${b##*_}; name=${b%_*}
  faults=$(field "$json" faults)
  [[ $faults == "[]" ]] && nf=0 || nf=$(echo "$faults" | awk -F', ' '{print NF}')
  echo "$name,$mode,$nf,$(field "$json" rms_interaction_force_n),$(field "$json" rms_base_velocity_error_mps),$(field "$json" goal_error_m),$(field "$json" intent_ticks),$(field "$json" running_ticks)" >> "$csv"
done

# Per task kind (name without the seed) and over everything: mean RMS force per mode, faults.
awk -F, 'NR > 1 {
  k = $1; sub(/_s[0-9]+$/, "", k)
  n[k, $2]++; f[k, $2] += $4; fl[k, $2] += ($3 > 0); keys[k] = 1
  g = ($1 ~ /^trial_/) ? "recorded leaders" : "motion model tasks"; groups[g] = 1
  N[g, $2]++; F[g, $2] += $4; FL[g, $2] += ($3 > 0)
} END {
  print "| task | runs | faulted (follow / intent) | RMS force follow N | RMS force intent N | intent vs follow |"
  print "|---|---|---|---|---|---|"; fflush()
  for (k in keys) {
    ff = f[k, "follow"] / n[k, "follow"]; fi = f[k, "intent"] / n[k, "intent"]
    printf "| %s | %d | %d / %d | %.2f | %.2f | %+.1f %% |\n", k, n[k, "follow"], fl[k, "follow"], fl[k, "intent"], ff, fi, 100 * (fi / ff - 1) | "sort"
  }
  close("sort")
  for (g in groups) {
    ff = F[g, "follow"] / N[g, "follow"]; fi = F[g, "intent"] / N[g, "intent"]
    printf "| **all %s** | %d | %d / %d | %.2f | %.2f | %+.1f %% |\n", g, N[g, "follow"], FL[g, "follow"], FL[g, "intent"], ff, fi, 100 * (fi / ff - 1)
  }
}' "$csv" > "$out/summary.md"
cat "$out/summary.md"
