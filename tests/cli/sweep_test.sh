#!/usr/bin/env bash
# Usage: sweep_test.sh TANDEM_LAB_BINARY CASE   (run from the repository root)
# tools/sweep.sh and `tandem-lab aggregate` on hand-made eval outputs. A stand-in tandem-lab
# (a script) fakes train and eval in milliseconds and hands `aggregate` to the real binary, so
# the orchestration (seeds to both commands, skipping finished runs, errors) is tested with
# the real aggregation and exactly known numbers. In run k (split seed k, training seed 1):
#   test:       mlp_float mse[h] = k h, const_vel 2, runtime k; mse_true = 2 x mse
#   test_noise: mlp_float mse[h] = 2 k h, const_vel 2, runtime k; mse_true = 2 x mse
# so over k = 1, 2, 3: test mlp_float h10 = 10, 20, 30 (mean 20, sd 10), h1-50 = 25.5 k
# (mean 51, sd 25.5), ratio h1-50 = 12.75 k (mean 25.5, sd 12.75); every value is exact in
# binary, so the checks compare with ==.
set -uo pipefail
lab=$(realpath "$1")
case_name=$2
tmp=$(mktemp -d /tmp/tandem_sweep.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

fail() { echo "FAIL [$case_name]: $*" >&2; echo "--- stdout:" >&2; cat "$tmp/out" >&2 2>/dev/null; echo "--- stderr:" >&2; cat "$tmp/err" >&2 2>/dev/null; exit 1; }
expect_rc() { [[ $1 == "$2" ]] || fail "exit code $1, expected $2"; }
expect_err() { grep -qF -- "$1" "$tmp/err" || fail "stderr lacks: $1"; }
expect_file() { grep -qF -- "$2" "$1" || fail "$1 lacks: $2"; }
json_check() {  # json_check PYTHON_EXPR... (j = sweep.json); one python3 for all: its start is slow
  python3 - "$tmp/out_dir/sweep.json" "$@" <<'PY' > "$tmp/json_check" 2>&1 || fail "sweep.json: $(cat "$tmp/json_check")"
import json, sys
j = json.load(open(sys.argv[1]))
bad = [e for e in sys.argv[2:] if not eval(e)]
print("\n".join("check failed: " + e for e in bad))
sys.exit(1 if bad else 0)
PY
}

# The stand-in tandem-lab. train writes "split=S seed=T" as the model; eval checks that its
# --split-seed is the model's (both commands get the run's seed) and writes results.json.
mkdir -p "$tmp/data" "$tmp/real"
echo "file,dyad,task,rep,follower,bad,split" | tee "$tmp/data/manifest.csv" > "$tmp/real/manifest.csv"
cat > "$tmp/fake_lab" <<EOF
#!/usr/bin/env bash
set -euo pipefail
echo "\$*" >> "$tmp/calls"
arg() { local k=\$1; shift; while [[ \$# -gt 1 ]]; do [[ \$1 == "\$k" ]] && { echo "\$2"; return; }; shift; done; }
case \$1 in
  --help) printf 'usage: tandem-lab <command>\ncommands:\n  aggregate x\n  eval     x\n  train    x\n' ;;
  aggregate) shift; exec "$lab" aggregate "\$@" ;;
  train)
    [[ \${2:-} == --help ]] && { echo "  --split-seed N"; exit 0; }
    [[ -z \${FAKE_TRAIN_FAIL:-} ]] || { echo "fake train failed" >&2; exit 1; }
    echo "method=engel batches=7\$(arg --split-seed "\$@") seconds=1.5 one_step_converged=1 stages_converged=50 stopped_by_time=0" >&2
    echo "split=\$(arg --split-seed "\$@") seed=\$(arg --seed "\$@")" > "\$(arg --out "\$@")"
    # MODEL.train.json as the trainer writes it; the sweep takes failed_stage from it.
    out=\$(arg --out "\$@"); echo "{\"stages_converged\":9,\"failed_stage\":1\$(arg --split-seed "\$@"),\"end\":\"x\"}" > "\${out%.tdm}.train.json" ;;
  eval)
    k=\$(arg --split-seed "\$@") out=\$(arg --out "\$@")
    grep -qx "split=\$k seed=1" "\$(arg --model "\$@")" || { echo "eval: split seed \$k, model \$(cat "\$(arg --model "\$@")")" >&2; exit 1; }
    mkdir -p "\$out"
    curve() { awk -v f="\$1" -v c="\$2" 'BEGIN { for (h = 1; h <= 100; ++h) printf "%s%.17g", (h > 1 ? ", " : ""), f * h + c }'; }
    square() { awk 'BEGIN { for (h = 1; h <= 100; ++h) printf "%s%d", (h > 1 ? ", " : ""), h * h }'; }
    set_json() {  # \$1 = name, \$2 = mlp factor per h
      printf ' "%s": {\n' "\$1"
      printf '  "mlp_float": {"mse": [%s], "mse_true": [%s]},\n' "\$(curve "\$2" 0)" "\$(curve \$((2 * \$2)) 0)"
      printf '  "const_vel": {"mse": [%s], "mse_true": [%s]},\n' "\$(curve 0 2)" "\$(curve 0 4)"
      printf '  "const_accel": {"mse": [%s], "mse_true": [%s]},\n' "\$(square)" "\$(square)"
      printf '  "kalman_ca": {"mse": [%s], "mse_true": [%s]},\n' "\$(curve 0 1)" "\$(curve 0 1)"
      printf '  "runtime": {"mse": [%s], "mse_true": [%s]}}' "\$(curve 0 "\$k")" "\$(curve 0 \$((2 * k)))"
    }
    { echo "{"; set_json test "\$k"; echo ","; set_json test_noise \$((2 * k)); echo ","
      echo ' "true_target": {"test": {"exact_trials": 1, "zero_phase_trials": 0}},'
      echo ' "baseline_fit": {"clean": {"fitted": 0}}'; echo "}"; } > "\$out/results.json" ;;
  *) echo "fake lab: unexpected \$1" >&2; exit 2 ;;
esac
EOF
chmod +x "$tmp/fake_lab"
sweep() { tools/sweep.sh "$tmp/data" "$tmp/real" "$tmp/out_dir" --lab "$tmp/fake_lab" --split-seeds 1,2,3 \
  --train-seeds 1 "$@" > "$tmp/out" 2> "$tmp/err"; echo $?; }

case $case_name in
  aggregate_exact)
    expect_rc "$(sweep --jobs 2)" 0
    json_check \
      "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['mse']['h10'] == {'mean': 20, 'sd': 10, 'n': 3, 'values': [10, 20, 30]}" \
      "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['mse']['h1-50']['mean'] == 51" \
      "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['mse']['h1-50']['sd'] == 25.5" \
      "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['ratio']['h1-50'] == {'mean': 25.5, 'sd': 12.75, 'n': 3, 'values': [12.75, 25.5, 38.25]}" \
      "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['ratio']['h100']['mean'] == 100" \
      "j['variants']['shipped']['sets']['test']['mlp_float']['true']['mse']['h1']['values'] == [2, 4, 6]" \
      "j['variants']['shipped']['sets']['test']['mlp_float']['true']['ratio']['h1']['values'] == [0.5, 1, 1.5]" \
      "j['variants']['shipped']['sets']['test_noise']['mlp_float']['filtered']['mse']['h10'] == {'mean': 40, 'sd': 20, 'n': 3, 'values': [20, 40, 60]}" \
      "j['variants']['shipped']['sets']['test']['runtime']['filtered']['ratio']['h25'] == {'mean': 1, 'sd': 0.5, 'n': 3, 'values': [0.5, 1, 1.5]}" \
      "j['variants']['shipped']['sets']['test']['const_vel']['true']['mse']['h50'] == {'mean': 4, 'sd': 0, 'n': 3, 'values': [4, 4, 4]}" \
      "list(j['variants']['shipped']['sets']) == ['test', 'test_noise'] and j['metrics'] == ['h1', 'h10', 'h25', 'h50', 'h100', 'h1-50']" \
      "[r['name'] for r in j['variants']['shipped']['runs']] == ['split1_seed1', 'split2_seed1', 'split3_seed1']"
    md=$tmp/out_dir/sweep.md
    expect_file "$md" "| mlp_float | 25.5 +- 13 (3 runs) | 51.0 +- 26 (3 runs) | 25.5 +- 13 (3 runs) | 51.0 +- 26 (3 runs) |"
    expect_file "$md" "| const_vel, (m/s)^2 | 2.000 +- 0 (3 runs) | 2.000 +- 0 (3 runs) | 4.000 +- 0 (3 runs) | 4.000 +- 0 (3 runs) |"
    expect_file "$md" "| mlp_float | 2.000 +- 1 | 20.0 +- 10 | 50.0 +- 25 | 100 +- 50 | 200 +- 100 | 51.0 +- 26 |"
    expect_file "$md" "| shipped | split2_seed1 |"
    # The best baseline per column: const_accel (h^2) ties kalman_ca (1) at h1 and is named
    # first; from h10 on kalman_ca (1) wins; mlp_float / best = k at h1, 10 k at h10.
    expect_file "$md" "| test, filtered | const_accel: 2.000 +- 1 | kalman_ca: 20.0 +- 10 | kalman_ca: 50.0 +- 25 |"
    # Growth over h1-50: mlp_float = k h has slope 1 and h50/h1 = 50 in every run.
    grep -qE -- "^\| mlp_float \| 1\.000 \+- [0-9.e-]+ \| 50\.0 \+- 0 \|" "$md" || fail "sweep.md lacks the growth row of mlp_float"
    expect_file "$tmp/out_dir/runs.csv" "shipped,split3_seed1,3,1,"
    expect_file "$tmp/out_dir/runs.csv" ",73,50,0,13"
    expect_file "$md" "| 73 | 50 | 0 | 13 |"
    # Both commands of a run got its split seed, training the shipped recipe's flags.
    grep -q -- "train .*--split-seed 2 --seed 1 --threads 1 --quiet --max-minutes 6 --max-batches 0 --out $tmp/out_dir/shipped/split2_seed1/model.tdm" "$tmp/calls" \
      || fail "train call: $(grep '^train' "$tmp/calls")"
    grep -q -- "--freeze-linear --threshold 0.05 --accel-weight 0.1 --stage-batches 15000 --min-stage-batches 200" "$tmp/calls" \
      || fail "train lacks the shipped recipe: $(grep '^train' "$tmp/calls")"
    grep -q -- "eval .*--stride 50 --threads 1 --sets val,test,test_noise --split-seed 2 " "$tmp/calls" \
      || fail "eval call: $(grep '^eval' "$tmp/calls")" ;;
  resume)
    # An interrupted sweep: run 1 finished, run 2's training failed, run 3 trained but its
    # eval never finished (eval.tmp only).
    expect_rc "$(sweep --split-seeds 1)" 0
    export FAKE_TRAIN_FAIL=1
    expect_rc "$(sweep --split-seeds 1,2)" 1
    unset FAKE_TRAIN_FAIL
    expect_err "training shipped split2 seed1 failed, see $tmp/out_dir/shipped/split2_seed1/train.log"
    expect_err "some runs failed (above); the aggregate holds the others"
    json_check "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['mse']['h10']['values'] == [10]"
    w3=$tmp/out_dir/shipped/split3_seed1
    mkdir -p "$w3/eval.tmp"
    echo "split=3 seed=1" > "$w3/model.tdm"
    echo 5 > "$w3/train_seconds"
    : > "$tmp/calls"
    expect_rc "$(sweep)" 0
    expect_err "shipped split1 seed1: done before, skipped"
    [[ $(grep -c '^train' "$tmp/calls") == 1 && $(grep -c '^eval' "$tmp/calls") == 2 ]] \
      || fail "expected 1 training (split 2) and 2 evals (2, 3) on resume, got: $(cat "$tmp/calls")"
    [[ ! -e $tmp/out_dir/shipped/split3_seed1/eval.tmp ]] || fail "eval.tmp left behind"
    json_check "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['mse']['h10']['values'] == [10, 20, 30]"
    # --table-only names what is missing and aggregates the rest; n = 1 has no sd.
    rm -rf "$tmp/out_dir/shipped/split2_seed1" "$tmp/out_dir/shipped/split3_seed1"
    : > "$tmp/calls"
    expect_rc "$(sweep --table-only)" 0
    expect_err "no results for shipped/split2_seed1 shipped/split3_seed1 (not in the aggregate)"
    grep -q '^train\|^eval' "$tmp/calls" && fail "--table-only ran: $(cat "$tmp/calls")"
    json_check "j['variants']['shipped']['sets']['test']['mlp_float']['filtered']['mse']['h10'] == {'mean': 10, 'sd': None, 'n': 1, 'values': [10]}"
    expect_file "$tmp/out_dir/sweep.md" "| mlp_float | 12.8 (1 run) | 25.5 (1 run) |" ;;
  errors)
    expect_rc "$(sweep --variants shipped,paper)" 2
    expect_err "--variants paper: '$tmp/fake_lab' train does not accept --paper"
    expect_rc "$(sweep --variants shiped)" 2
    expect_err "--variants expects a comma list of shipped, paper; got 'shiped'"
    expect_rc "$(sweep --split-seeds 1,x)" 2
    expect_err "--split-seeds expects non-negative integers separated by commas or spaces, got '1,x'"
    expect_rc "$(sweep --minutes 0)" 2
    expect_err "--minutes expects a number of minutes > 0, got '0'"
    expect_rc "$(sweep --batches -5)" 2
    expect_err "--batches expects a whole number of batches >= 0, got '-5'"
    expect_rc "$(sweep --lab /nonexistent)" 2
    expect_err "--lab '/nonexistent': not an executable"
    expect_rc "$(sweep --table-only)" 2
    expect_err "no finished run under"
    # aggregate itself: runs of one variant must hold the same rows.
    expect_rc "$(sweep --split-seeds 1,2)" 0
    r1=$tmp/out_dir/shipped/split1_seed1/eval/results.json r2=$tmp/out_dir/shipped/split2_seed1/eval/results.json
    "$lab" aggregate --out "$tmp" "a/r1=$r1" "a/r2=$r2" "b/r1=$r2" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 0
    expect_file "$tmp/sweep.md" "## Variants compared: test, h1-50 / const_vel (filtered target)"
    expect_file "$tmp/sweep.md" "| mlp_float | 19.1 +- 9 (2 runs) | 25.5 (1 run) |"
    sed -i 's/"runtime"/"other"/' "$tmp/out_dir/shipped/split2_seed1/eval/results.json"
    "$lab" aggregate --out "$tmp" "a/r1=$tmp/out_dir/shipped/split1_seed1/eval/results.json" \
      "a/r2=$tmp/out_dir/shipped/split2_seed1/eval/results.json" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 1
    expect_err "split2_seed1/eval/results.json: set test: predictor 'other' where 'runtime' was, expected the layout of"
    "$lab" aggregate --out "$tmp" "a/r1=$tmp/nothing.json" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 1
    expect_err "$tmp/nothing.json: cannot read, expected a \`tandem-lab eval\` results.json"
    "$lab" aggregate --out "$tmp" "r1=$tmp/x.json" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "run 'r1=$tmp/x.json': expected VARIANT/RUN=RESULTS_JSON"
    "$lab" aggregate --out "$tmp" --horizons 1,500 "a/r1=$tmp/out_dir/shipped/split1_seed1/eval/results.json" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 1
    expect_err "test.mlp_float has 100 horizons, expected at least 500" ;;
  results_tables)
    # The sweep's tables go between a document's markers, headings one level down; again
    # replaces them (nothing duplicated); a document without both markers is refused as it is.
    expect_rc "$(sweep)" 0
    b='<!-- sweep.md begins: generated by tools/results_tables.sh, do not edit -->'
    e='<!-- sweep.md ends -->'
    printf 'intro\n%s\nstale table\n%s\noutro\n' "$b" "$e" > "$tmp/doc.md"
    tools/results_tables.sh "$tmp/out_dir" "$tmp/doc.md" > "$tmp/out" 2> "$tmp/err" || fail "results_tables.sh failed"
    tools/results_tables.sh "$tmp/out_dir" "$tmp/doc.md" > "$tmp/out" 2> "$tmp/err" || fail "second results_tables.sh failed"
    grep -q "stale table" "$tmp/doc.md" && fail "the old table was kept"
    [[ $(grep -c '^## Seed sweep$' "$tmp/doc.md") == 1 ]] || fail "expected the sweep's title once, as ##"
    { echo intro; echo "$b"; sed 's/^#/##/' "$tmp/out_dir/sweep.md"; echo "$e"; echo outro; } > "$tmp/want.md"
    cmp -s "$tmp/want.md" "$tmp/doc.md" || fail "document differs from the sweep's tables: $(diff "$tmp/want.md" "$tmp/doc.md" | head -5)"
    printf 'no markers\n' > "$tmp/bad.md"
    tools/results_tables.sh "$tmp/out_dir" "$tmp/bad.md" > "$tmp/out" 2> "$tmp/err"
    expect_rc $? 2
    expect_err "expected exactly one line '$b' and one '$e', found 0 and 0"
    [[ $(cat "$tmp/bad.md") == "no markers" ]] || fail "a refused document was changed" ;;
  *) fail "unknown case" ;;
esac
echo "ok [$case_name]"
