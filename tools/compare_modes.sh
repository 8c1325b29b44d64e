#!/usr/bin/env bash
# Closed-loop comparison of the control modes: every (task, seed) of the motion model and every
# recorded leader trial, run in follow and in a second mode (--mode: intent, the default, or
# preview) with the same config, whole tasks. "intent" below stands for that second mode.
# Writes OUT/runs/*.json (each run's --summary-json), OUT/runs.csv (one row per run),
# OUT/changes.csv and OUT/changes.png (intent's change per task, plotted when gnuplot is there) and
# OUT/summary.md (per task: faults, RMS interaction force per mode, mean +- sd over seeds, and
# intent's change; then a second table of the pHRI measures per mode: peak force, the human's
# positive work and intent's change of it, lag behind the leader, base jerk, time to complete, the
# human's mean vertical force: their share of the weight).
#
# Usage: tools/compare_modes.sh [--out DIR] [--config FILE] [--tasks "a b ..."] [--seeds "1 2 ..."]
#                               [--leader-trials "f1.csv f2.csv ..."] [--jobs 2] [--tandem BIN]
#                               [--mode intent|preview]
#                               [--table-only]   (rebuild runs.csv and summary.md from OUT/runs)
# Defaults: all twelve tasks x seeds 1-4 (48 runs per mode), no recorded leaders, 2 jobs.
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/compare config=config/sim.yaml jobs=2 tandem=build/release/bin/tandem-sim
tasks="lateral_left lateral_right forward backward rotate_ccw rotate_cw hallway_left hallway_right lift_forward lift_lateral open_short open_long"
seeds="1 2 3 4"
trials="" table_only=0 cmp=intent
while (( $# )); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --leader-trials) trials=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --tandem) tandem=$2; shift 2 ;;
    --mode) cmp=$2; shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "compare_modes.sh: unknown argument '$1' (--out --config --tasks --seeds --leader-trials --jobs --tandem --mode --table-only)" >&2; exit 2 ;;
  esac
done
[[ $cmp == intent || $cmp == preview ]] || { echo "compare_modes.sh: --mode: expected intent or preview, got '$cmp'" >&2; exit 2; }
[[ -x $tandem ]] || { echo "compare_modes.sh: $tandem not built (cmake --build --preset release --target tandem-sim)" >&2; exit 2; }
[[ -f $config ]] || { echo "compare_modes.sh: config '$config' not found" >&2; exit 2; }
for f in $trials; do [[ -f $f ]] || { echo "compare_modes.sh: leader trial '$f' not found" >&2; exit 2; }; done
mkdir -p "$out/runs"
if [[ $table_only == 0 ]]; then
jobs_file=$out/jobs.txt; : > "$jobs_file"
for mode in follow $cmp; do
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
# A key the JSON lacks (a run from before it existed) is an empty cell, not the end of the script.
field() { grep -m1 "\"$2\":" "$1" | sed -E 's/^[^:]*: *//; s/,$//; s/"//g' || true; }
csv=$out/runs.csv
# Appended after the first columns, which compare_spread.sh and tests/cli/spread_test.sh read.
phri_keys="peak_interaction_force_n human_work_j human_positive_work_j lag_s lag_correlation base_jerk_rms_mps3 time_to_complete_s rms_planar_force_n human_vertical_force_mean_n"
echo "name,mode,faults,rms_force_n,rms_base_err_mps,goal_error_m,intent_ticks,running_ticks,${phri_keys// /,}" > "$csv"
for json in "$out"/runs/*.json; do
  b=$(basename "$json" .json); mode=${b##*_}; name=${b%_*}
  faults=$(field "$json" faults)
  [[ $faults == "[]" ]] && nf=0 || nf=$(echo "$faults" | awk -F', ' '{print NF}')
  row="$name,$mode,$nf,$(field "$json" rms_interaction_force_n),$(field "$json" rms_base_velocity_error_mps),$(field "$json" goal_error_m),$(field "$json" intent_ticks),$(field "$json" running_ticks)"
  for k in $phri_keys; do row+=",$(field "$json" "$k")"; done
  echo "$row" >> "$csv"
done

# Per task kind (name without the seed) and over everything: RMS force per mode as mean +-
# sample sd over the seeds, intent's change per seed (mean +- sd), faulted runs. The bold rows:
# the change of the means over all runs, and for the motion model per seed over its tasks.
python3 - "$csv" "$cmp" > "$out/summary.md" <<'PY'
import collections, csv, re, statistics as st, sys
M = sys.argv[2]  # the mode compared with follow
by = collections.defaultdict(dict)  # task -> seed -> mode -> RMS force
faulted = collections.defaultdict(lambda: [0, 0])
for r in csv.DictReader(open(sys.argv[1])):
    m = re.match(r"(.*)_s(\d+)$", r["name"])
    task, seed = (m.group(1), int(m.group(2))) if m else (r["name"], 0)
    by[task].setdefault(seed, {})[r["mode"]] = float(r["rms_force_n"])
    faulted[task][0 if r["mode"] == "follow" else 1] += int(r["faults"]) > 0
def ms(v, fmt="%.2f", sd_fmt=None):
    return (fmt % st.mean(v)) + (" +- " + (sd_fmt or fmt) % st.stdev(v) if len(v) > 1 else "")
print(f"| task | runs | faulted (follow / {M}) | RMS force follow N | RMS force {M} N | {M} vs follow, per seed |")
print("|---|---|---|---|---|---|")
groups = {"motion model tasks": collections.defaultdict(lambda: [[], []]), "recorded leaders": collections.defaultdict(lambda: [[], []])}
gfault = collections.defaultdict(lambda: [0, 0])
for task in sorted(by):
    seeds = [s for s in sorted(by[task]) if {"follow", M} <= by[task][s].keys()]
    f = [by[task][s]["follow"] for s in seeds]
    i = [by[task][s][M] for s in seeds]
    change = [100 * (b / a - 1) for a, b in zip(f, i)]
    print(f"| {task} | {len(seeds)} | {faulted[task][0]} / {faulted[task][1]} | {ms(f)} | {ms(i)} | {ms(change, '%+.1f')} % |")
    g = "recorded leaders" if task.startswith("trial_") else "motion model tasks"
    for s, a, b in zip(seeds, f, i):
        groups[g][s][0].append(a)
        groups[g][s][1].append(b)
    gfault[g][0] += faulted[task][0]
    gfault[g][1] += faulted[task][1]
for g, per in groups.items():
    f = [x for v in per.values() for x in v[0]]
    i = [x for v in per.values() for x in v[1]]
    if not f:
        continue
    extra = ""
    if g == "motion model tasks" and len(per) > 1:
        cs = [100 * (st.mean(v[1]) / st.mean(v[0]) - 1) for _, v in sorted(per.items())]
        extra = f" (per seed over its tasks: {st.mean(cs):+.1f} +- {st.stdev(cs):.1f} %)"
    print(f"| **all {g}** | {len(f)} | {gfault[g][0]} / {gfault[g][1]} | {st.mean(f):.2f} | {st.mean(i):.2f} | {100 * (st.mean(i) / st.mean(f) - 1):+.1f} %{extra} |")

# The pHRI measures (app/interaction_metrics.hpp), same runs: per mode mean +- sd over the
# seeds; a measure a run could not give (null: no ground truth, the table never settled at the
# goal) is left out of its mean, and the cell says how many runs it has.
def value(r, k):
    v = r.get(k)
    return None if v in (None, "", "null") else float(v)
keys = ["rms_planar_force_n", "peak_interaction_force_n", "human_positive_work_j", "human_vertical_force_mean_n", "lag_s", "base_jerk_rms_mps3", "time_to_complete_s"]
pm = collections.defaultdict(dict)  # task -> seed -> mode -> row
for r in csv.DictReader(open(sys.argv[1])):
    m = re.match(r"(.*)_s(\d+)$", r["name"])
    task, seed = (m.group(1), int(m.group(2))) if m else (r["name"], 0)
    pm[task].setdefault(seed, {})[r["mode"]] = {k: value(r, k) for k in keys}
def cell(v, n, fmt):
    v = [x for x in v if x is not None]
    if not v:
        return "-"
    return ms(v, fmt) + (f" ({len(v)} of {n})" if len(v) < n else "")
def mean_cell(v, n, fmt):  # the bold rows: means, as in the first table
    return (fmt % st.mean(v) + (f" ({len(v)} of {n})" if len(v) < n else "")) if v else "-"
def change(f, i):
    c = [100 * (b / a - 1) for a, b in zip(f, i) if a and b is not None]
    return ms(c, "%+.1f", "%.1f") + " %" if c else "-"
# Planar: the net horizontal force on the table, the drag the person feels (the RMS force of
# the first table carries the table's weight share, which no controller removes).
with_change = {"rms_planar_force_n": "planar force", "human_positive_work_j": "positive work"}
cols = [("rms planar force", "N", "rms_planar_force_n", "%.2f"),
        ("peak force", "N", "peak_interaction_force_n", "%.1f"),
        ("positive work", "J", "human_positive_work_j", "%.1f"),
        ("lag", "s", "lag_s", "%.3f"),
        ("base jerk rms", "m/s^3", "base_jerk_rms_mps3", "%.2f"),
        ("time to complete", "s", "time_to_complete_s", "%.2f"),
        # what the person carries of the table's weight: a lower robot-side force must not be
        # load handed to the person (last, so the columns before it keep their places)
        ("human vertical force", "N", "human_vertical_force_mean_n", "%.1f")]
head = ["task", "runs"]
for name, unit, k, _ in cols:
    head += [f"{name} follow {unit}", f"{name} {M} {unit}"]
    if k in with_change:
        head.append(f"{with_change[k]} {M} vs follow, per seed")
print()
print("| " + " | ".join(head) + " |")
print("|" + "---|" * len(head))
gm = {"motion model tasks": collections.defaultdict(lambda: [[], []]), "recorded leaders": collections.defaultdict(lambda: [[], []])}
for task in sorted(pm):
    seeds = [s for s in sorted(pm[task]) if {"follow", M} <= pm[task][s].keys()]
    row = [task, str(len(seeds))]
    g = "recorded leaders" if task.startswith("trial_") else "motion model tasks"
    for name, unit, k, fmt in cols:
        f = [pm[task][s]["follow"][k] for s in seeds]
        i = [pm[task][s][M][k] for s in seeds]
        row += [cell(f, len(seeds), fmt), cell(i, len(seeds), fmt)]
        if k in with_change:
            row.append(change(f, i))
        gm[g][k][0].extend(f)
        gm[g][k][1].extend(i)
    print("| " + " | ".join(row) + " |")
for g, per in gm.items():
    if not per:
        continue
    n = len(per[cols[0][2]][0])
    row = [f"**all {g}**", str(n)]
    for name, unit, k, fmt in cols:
        f, i = ([x for x in v if x is not None] for v in per[k])
        row += [mean_cell(f, n, fmt), mean_cell(i, n, fmt)]
        if k in with_change:
            row.append(f"{100 * (st.mean(i) / st.mean(f) - 1):+.1f} %" if f and i and st.mean(f) else "-")
    print("| " + " | ".join(row) + " |")
PY

# The plot (docs/partner.md): per task, intent's change against follow of the means over its
# seeds, for the RMS force, the planar force and the human's positive work.
python3 - "$csv" "$cmp" > "$out/changes.csv" <<'PY'
import collections, csv, re, statistics as st, sys
M = sys.argv[2]  # the mode compared with follow
keys = ["rms_force_n", "rms_planar_force_n", "human_positive_work_j"]
vals = collections.defaultdict(lambda: {"follow": collections.defaultdict(list), M: collections.defaultdict(list)})
for r in csv.DictReader(open(sys.argv[1])):
    task = re.sub(r"_s\d+$", "", r["name"]).replace("trial_", "rec:")
    for long, short in (("cmu-mocap-131_131_", "cmu"), ("panda-comanip_", "panda_"), ("kth-handover_sample_", "kth_")):
        task = task.replace(long, short)
    for k in keys:
        if r.get(k) not in (None, "", "null"):
            vals[task][r["mode"]][k].append(float(r[k]))
print("task," + ",".join(keys))
for task in sorted(vals, key=lambda t: (t.startswith("rec:"), t)):
    cells = []
    for k in keys:
        f, i = vals[task]["follow"][k], vals[task][M][k]
        cells.append(f"{100 * (st.mean(i) / st.mean(f) - 1):.2f}" if f and i and st.mean(f) else "NaN")
    print(task + "," + ",".join(cells))
PY
if command -v gnuplot > /dev/null; then
  gnuplot <<GP || echo "compare_modes.sh: gnuplot failed; no $out/changes.png" >&2
set terminal pngcairo size 1400,700 noenhanced
set output "$out/changes.png"
set datafile separator ","
set title "$cmp against follow: change of the mean over seeds, per task (negative = less)"
set ylabel "%"
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.8 border -1
set xtics rotate by -45 scale 0
set bmargin 6
set rmargin 6
set grid ytics
set key top left
set yrange [-60:20]
plot "$out/changes.csv" using 2:xtic(1) title "RMS interaction force", \\
     "" using 3 title "RMS planar (net horizontal) force", \\
     "" using 4 title "human's positive work"
GP
else
  echo "compare_modes.sh: gnuplot not installed (tools/deps.sh plot); no $out/changes.png" >&2
fi
cat "$out/summary.md"
