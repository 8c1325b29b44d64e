#!/usr/bin/env bash
# Usage: spread_test.sh CASE   (run from the repository root)
# The report scripts behind docs/results.md's spreads (tools/eval_spread.sh, loro_spread.sh,
# stats_spread.sh, compare_spread.sh; compare_modes.sh's tables) on hand-made inputs whose mean
# and sd are known exactly:
# run k (k = 1, 2, 3) has const_vel mse[h] = 2 and mlp_float mse[h] = k, so mlp_float's h1-50
# mean is k (mean 2, sd 1) and its ratio to const_vel k / 2 (mean 1, sd 0.5); each script's
# errors name the directory and what is missing.
set -uo pipefail
case_name=$1
tmp=$(mktemp -d /tmp/tandem_spread.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

fail() { echo "FAIL [$case_name]: $*" >&2; echo "--- stdout:" >&2; cat "$tmp/out" >&2 2>/dev/null; echo "--- stderr:" >&2; cat "$tmp/err" >&2 2>/dev/null; exit 1; }
expect_rc() { [[ $1 == "$2" ]] || fail "exit code $1, expected $2"; }
expect_out() { grep -qF -- "$1" "$tmp/out" || fail "stdout lacks: $1"; }
expect_err() { grep -qF -- "$1" "$tmp/err" || fail "stderr lacks: $1"; }

# results.json of `tandem-lab eval` for run k: sets all / all_noise (noise doubles mlp's error),
# true target = 2 x the filtered one; runtime = const_vel (ratio 1) except run 3 (ratio 1.5).
results_json() {  # results_json K FILE
  mkdir -p "$(dirname "$2")"
  python3 - "$1" "$2" <<'PY'
import json, sys
k, path = int(sys.argv[1]), sys.argv[2]
def curve(v):
    return {"mse": [v] * 100, "mse_true": [2 * v] * 100}
def set_(scale):
    return {"const_vel": curve(2.0), "mlp_float": curve(scale * k), "mlp_fixed": curve(scale * k * 1.01),
            "runtime": curve(3.0 if k == 3 else 2.0)}
json.dump({"all": set_(1), "all_noise": set_(2), "true_target": {}}, open(path, "w"))
PY
}

# compare_modes.sh summaries (one key per line, as app/summary.cpp writes them): task a, seeds
# 1-3, follow and MODE; each measure x - 1, x, x + 1 (sd 1) or constant; MODE's time to complete
# null on seed 3 (never settled).
summary() {  # summary FILE RMS [KEY VALUE]...
  local f=$1; shift
  { echo "{"; echo "  \"faults\": [],"; echo "  \"rms_interaction_force_n\": $1,"; shift
    echo "  \"intent_ticks\": 1,"; echo "  \"running_ticks\": 1,"
    while (( $# )); do echo "  \"$1\": $2,"; shift 2; done
    echo "  \"goal_error_m\": 0.01"; echo "}"; } > "$f"
}
task_a_runs() {  # task_a_runs DIR MODE
  for s in 1 2 3; do
    summary "$1/a_s${s}_follow.json" 10 rms_planar_force_n 12 peak_interaction_force_n $((28 + s)) \
      human_positive_work_j 10 lag_s 0.3 base_jerk_rms_mps3 $((3 + s)) time_to_complete_s $((14 + s)) \
      human_vertical_force_mean_n 90
    summary "$1/a_s${s}_$2.json" 9 rms_planar_force_n $((5 + s)) peak_interaction_force_n $((18 + s)) \
      human_positive_work_j $((7 + s)) lag_s 0.2 base_jerk_rms_mps3 6 \
      human_vertical_force_mean_n $((87 + s)) \
      time_to_complete_s "$( ((s == 3)) && echo null || echo $((14 + s)) )"
  done
}

case $case_name in
  eval_spread)
    for k in 1 2 3; do results_json $k "$tmp/e$k/results.json"; done
    tools/eval_spread.sh all "$tmp/e1" "$tmp/e2" "$tmp/e3" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    expect_out "| all, mean h1-50 over 3 runs |"
    expect_out "| mlp_float | 2 +- 1 | 1.000 +- 0.5 | 4 +- 2 | 1.000 +- 0.5 |"
    expect_out "| const_vel | 2 +- 0 | 1.000 +- 0 | 4 +- 0 | 1.000 +- 0 |"
    tools/eval_spread.sh nope "$tmp/e1" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 1
    expect_err "$tmp/e1/results.json: no set 'nope' (has: all, all_noise)"
    tools/eval_spread.sh all "$tmp/missing" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "'$tmp/missing': no results.json"
    ;;
  loro_spread)
    mkdir -p "$tmp/real"
    printf 'file,dyad,task,rep,follower,bad,split\ntrials/rec_a.csv,0,x,0,0,0,train\ntrials/rec_b.csv,1,x,0,0,0,train\n' \
      > "$tmp/real/manifest.csv"
    for k in 1 2 3; do
      for d in 0 1; do results_json $k "$tmp/s$k/rec$d/eval/results.json"; done
    done
    tools/loro_spread.sh "$tmp/real" "$tmp/s1" "$tmp/s2" "$tmp/s3" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    # runtime 1, 1, 1.5: mean 7/6, sd 0.289; mlp 0.5, 1, 1.5; fixed +1 % in every run
    expect_out "| rec_a | **1.167 +- 0.289** | 1.500 | 1.000 +- 0.500 | 1.167 +- 0.289 | 1.167 +- 0.289 | +1.00 +- 0.00 | +1.00 % |"
    expect_out "run 3 ($tmp/s3): worst runtime 1.500, geometric mean 1.500, recordings > 1.000: 2"
    rm "$tmp/s2/rec1/eval/results.json"
    tools/loro_spread.sh "$tmp/real" "$tmp/s1" "$tmp/s2" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 1
    expect_err "$tmp/s2/rec1/eval/results.json: missing"
    ;;
  stats_spread)
    for k in 1 2 3; do
      mkdir -p "$tmp/st$k"
      python3 - "$k" "$tmp/st$k/stats.json" <<'PY'
import json, sys
k, path = int(sys.argv[1]), sys.argv[2]
speed = {"mean": k, "p10": k, "p50": k, "p90": k, "p99": k, "rest_fraction": 0.5}
bands = {"edges_hz": [0, 0.5, 1, 2, 4, 8, 20, 100], "fraction": [0.5, 0.25, 0.125, 0.0625, 0.03125, 0, 0],
         "centroid_hz": k}
f = {"duration_s": 100 * k, "velocity_variance": 0.5 * k, "accel_rms_horizontal_mps2": k,
     "accel_rms_vertical_mps2": k, "speed_horizontal": speed, "speed_vertical": speed,
     "bands_horizontal": bands, "bands_vertical": bands, "cv_mse": [k] * 100}
json.dump({"all": {"filtered": f, "zero_phase": f}}, open(path, "w"))
PY
    done
    tools/stats_spread.sh "$tmp/st1" "$tmp/st2" "$tmp/st3" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    expect_out "| statistic (filtered velocity) | mean +- sd over 3 | st1 | st2 | st3 |"
    expect_out "| duration [s] | 200 +- 1e+02 | 100 | 200 | 300 |"
    expect_out "| band h 2-4 Hz | 0.0625 +- 0 | 0.0625 | 0.0625 | 0.0625 |"
    expect_out "| cv_norm h=50 | 1 +- 0 | 1 | 1 | 1 |"   # k / (2 * 0.5 k)
    tools/stats_spread.sh "$tmp/none" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "'$tmp/none': no stats.json"
    ;;
  compare_spread)
    # model m: follow 10 N everywhere; intent 10 - m on task a (seeds 1, 2), 10 + m on the trial
    for m in 1 2 3; do
      mkdir -p "$tmp/c$m"
      {
        echo "name,mode,faults,rms_force_n,rms_base_err_mps,goal_error_m,intent_ticks,running_ticks"
        for s in 1 2; do
          echo "a_s$s,follow,0,10,0,0,0,1"
          echo "a_s$s,intent,$((m == 3 ? 1 : 0)),$((10 - m)),0,0,1,1"
        done
        echo "trial_r,follow,0,10,0,0,0,1"
        echo "trial_r,intent,0,$((10 + m)),0,0,1,1"
      } > "$tmp/c$m/runs.csv"
    done
    tools/compare_spread.sh "$tmp/c1" "$tmp/c2" "$tmp/c3" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    expect_out "| a | -10.0 / -20.0 / -30.0 | -20.0 +- 10.0 % |"
    expect_out "| **all recorded leaders** | +10.0 / +20.0 / +30.0 | +20.0 +- 10.0 % |"
    expect_out "runs faulted (follow / intent) per model: 0 / 0, 0 / 0, 0 / 2"
    grep -v "a_s2" "$tmp/c2/runs.csv" > "$tmp/x" && mv "$tmp/x" "$tmp/c2/runs.csv"
    tools/compare_spread.sh "$tmp/c1" "$tmp/c2" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 1
    expect_err "$tmp/c2: other tasks or seeds than $tmp/c1"
    ;;
  compare_modes_table)
    # tools/compare_modes.sh --table-only on task_a_runs. trial_old is a run from before the
    # pHRI keys: empty cells, and the script goes on.
    mkdir -p "$tmp/cm/runs"
    task_a_runs "$tmp/cm/runs" intent
    summary "$tmp/cm/runs/trial_old_follow.json" 10
    summary "$tmp/cm/runs/trial_old_intent.json" 10
    tools/compare_modes.sh --out "$tmp/cm" --table-only --tandem /bin/true > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    head -1 "$tmp/cm/runs.csv" > "$tmp/out"
    expect_out "name,mode,faults,rms_force_n,rms_base_err_mps,goal_error_m,intent_ticks,running_ticks,peak_interaction_force_n,human_work_j,human_positive_work_j,lag_s,lag_correlation,base_jerk_rms_mps3,time_to_complete_s,rms_planar_force_n,human_vertical_force_mean_n"
    cp "$tmp/cm/summary.md" "$tmp/out"
    expect_out "| a | 3 | 0 / 0 | 10.00 +- 0.00 | 9.00 +- 0.00 | -10.0 +- +0.0 % |"
    # planar: follow 12, intent 6, 7, 8: per seed -50, -41.7, -33.3 %
    expect_out "| a | 3 | 12.00 +- 0.00 | 7.00 +- 1.00 | -41.7 +- 8.3 % | 30.0 +- 1.0 | 20.0 +- 1.0 | 10.0 +- 0.0 | 9.0 +- 1.0 | -10.0 +- 10.0 % | 0.300 +- 0.000 | 0.200 +- 0.000 | 5.00 +- 1.00 | 6.00 +- 0.00 | 16.00 +- 1.00 | 15.50 +- 0.71 (2 of 3) | 90.0 +- 0.0 | 89.0 +- 1.0 |"
    expect_out "| **all motion model tasks** | 3 | 12.00 | 7.00 | -41.7 % | 30.0 | 20.0 | 10.0 | 9.0 | -10.0 % | 0.300 | 0.200 | 5.00 | 6.00 | 16.00 | 15.50 (2 of 3) | 90.0 | 89.0 |"
    expect_out "| trial_old | 1 | - | - | - | - | - | - | - | - | - | - | - | - | - | - | - | - |"
    # The plot's data: per task the change of the means (RMS 9 vs 10, planar 7 vs 12, positive
    # work 9 vs 10); the old run has only the RMS force.
    cp "$tmp/cm/changes.csv" "$tmp/out"
    expect_out "task,rms_force_n,rms_planar_force_n,human_positive_work_j"
    expect_out "a,-10.00,-41.67,-10.00"
    expect_out "rec:old,0.00,NaN,NaN"
    if command -v gnuplot > /dev/null; then
      [[ -s $tmp/cm/changes.png ]] || fail "gnuplot is installed but no changes.png"
    fi
    ;;
  compare_predictors_table)
    # tools/compare_predictors.sh --table-only: preview with two predictors, each dir made by
    # task_a_runs (the oracle's with RMS force 8 in preview: -20 %); the table takes each
    # summary.md's bold rows.
    for p in float oracle; do
      mkdir -p "$tmp/cp/preview_$p/runs"
      task_a_runs "$tmp/cp/preview_$p/runs" preview
    done
    for s in 1 2 3; do sed -i 's/"rms_interaction_force_n": 9,/"rms_interaction_force_n": 8,/' "$tmp/cp/preview_oracle/runs/a_s${s}_preview.json"; done
    tools/compare_predictors.sh --out "$tmp/cp" --modes preview --predictors "float oracle" \
      --table-only --tandem /bin/true > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    expect_out "| preview | float | motion model tasks | 3 | 0 / 0 | -10.0 % | -41.7 % | -10.0 % | 0.300 | 0.200 |"
    expect_out "| preview | oracle | motion model tasks | 3 | 0 / 0 | -20.0 % | -41.7 % | -10.0 % | 0.300 | 0.200 |"
    grep -q '^  predictor: oracle ' "$tmp/cp/config_oracle.yaml" || fail "config_oracle.yaml does not set the predictor"
    cp "$tmp/cp/preview_float/summary.md" "$tmp/out"
    expect_out "| task | runs | faulted (follow / preview) | RMS force follow N | RMS force preview N | preview vs follow, per seed |"
    tools/compare_predictors.sh --out "$tmp/cp" --modes "preview lead" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "compare_predictors.sh: --modes: expected intent and/or preview, got 'lead'"
    tools/compare_predictors.sh --modes preview > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "compare_predictors.sh: --out DIR is required"
    tools/compare_modes.sh --mode lead > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "compare_modes.sh: --mode: expected intent or preview, got 'lead'"
    ;;
  *) fail "unknown case" ;;
esac
echo "PASS [$case_name]"
