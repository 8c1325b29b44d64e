#!/usr/bin/env bash
# Seed sweep (issue 11 item 2): train and evaluate the intent MLP for every split seed x training
# seed x variant, then mean +- sd over the runs per variant, set, predictor, target and horizon
# (`tandem-lab aggregate`). The training is the shipped recipe of docs/results.md "Commands";
# --split-seed S goes to both train and eval. What a split seed changes: which development
# dyads train and which validate (tools/data/dataset.cpp split_by_dyad). The test dyads are the
# manifest's (split = test, dyads 16-19 of the v5 study) whatever the seed: train and every
# choice made in it never load them (load_dataset leaves them out unless eval asks), and eval's
# baseline fit refuses them.
#
# usage: tools/sweep.sh SYNTH_DIR REAL_ALL_DIR OUT_DIR [options]
#   --split-seeds LIST   dyad split seeds, comma or space separated (1,2,3)
#   --train-seeds LIST   training seeds: init, batch sampling, noise copy (1,2)
#   --variants LIST      shipped[,paper]: shipped = the shipped recipe; paper = `tandem-lab train
#                        --paper` on the synthetic study (needs a tandem-lab whose train accepts
#                        --paper). What each variant trains with: train_args() below
#   --minutes M          wall budget of one training, load excluded (6: the shipped recipe's).
#                        It is wall time (train --max-minutes): on a loaded machine a training
#                        does fewer batches and may stop before its stages converge
#                        (runs.csv stopped_by_time = 1), i.e. the result depends on the load.
#                        Default sweep (6 runs, 2 jobs): idle 2 cores ~21-28 min (trainings end
#                        converged after 3-4.5 min, at most 6; load ~0.5 min; eval ~2.6 min CPU);
#                        measured 17 Dec 2026 on this 2-core machine shared with other builds
#                        and trainings (load 4-9): 43.5 min, four of six trainings stopped by
#                        time; the last two runs, on a quieter machine, took 8.5 min together
#                        Idle, 18 Dec 2026 (load 0.3): 20.4 min, five of six trainings
#                        converged (114-309 s), one stopped by the budget (381 s, stage 46)
#   --batches N          batch budget of one training (train --max-batches), 0 = none (0): a
#                        load-independent end; with it, make --minutes generous so that the
#                        batches, not the clock, end every run, and runs repeat under any load
#   --jobs N             runs in parallel, each training and eval with --threads 1 (2)
#   --stride N           eval window stride (50, as docs/results.md)
#   --sets LIST          eval sets (val,test,test_noise)
#   --config FILE        eval's runtime row (this checkout's config/sim.yaml)
#   --lab PATH           tandem-lab binary (build/release/bin/tandem-lab)
#   --train-args "..."   extra tandem-lab train options, appended for every variant
#   --table-only         no training or eval: rebuild the aggregate from OUT_DIR's finished runs
#                        (those of the seeds and variants given; missing ones are named)
# Writes OUT_DIR/<variant>/split<S>_seed<T>/ (model.tdm, train.log, train_seconds, eval/ with
# eval's results.json and CSVs, eval.log, eval_seconds), OUT_DIR/runs.csv (per run: seconds,
# batches, stages converged, stopped by time), OUT_DIR/sweep.json and OUT_DIR/sweep.md.
# Resumable: a run with eval/results.json is skipped, a finished training (train_seconds) is
# not repeated; eval writes to eval.tmp/ and renames it when complete, so an interrupted run is
# redone, never half counted. With --table-only, SYNTH_DIR and REAL_ALL_DIR are not read.
set -euo pipefail

die() { echo "sweep.sh: $*" >&2; exit 2; }
[[ $# -ge 3 ]] || die "usage: tools/sweep.sh SYNTH_DIR REAL_ALL_DIR OUT_DIR [options] (see the script's header)"
SYNTH=$1 REAL=$2 OUT=$3
shift 3
HERE=$(cd "$(dirname "$0")" && pwd)
SPLITS="1,2,3" SEEDS="1,2" VARIANTS=shipped MIN=6 BATCHES=0 JOBS=2 STRIDE=50 SETS=val,test,test_noise
CONFIG=$HERE/../config/sim.yaml LAB=$HERE/../build/release/bin/tandem-lab EXTRA="" TABLE_ONLY=0
while [[ $# -gt 0 ]]; do
  [[ $1 == --table-only || $# -ge 2 ]] || die "option $1 needs a value"
  case $1 in
    --split-seeds) SPLITS=$2; shift 2 ;;
    --train-seeds) SEEDS=$2; shift 2 ;;
    --variants) VARIANTS=$2; shift 2 ;;
    --minutes) MIN=$2; shift 2 ;;
    --batches) BATCHES=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --stride) STRIDE=$2; shift 2 ;;
    --sets) SETS=$2; shift 2 ;;
    --config) CONFIG=$2; shift 2 ;;
    --lab) LAB=$2; shift 2 ;;
    --train-args) EXTRA=$2; shift 2 ;;
    --table-only) TABLE_ONLY=1; shift ;;
    *) die "unknown option '$1' (see the script's header)" ;;
  esac
done

seed_list() {  # $1 = flag, $2 = list, $3 = name of the array to fill (in this shell: die exits)
  local s
  local -n into=$3
  into=()
  for s in ${2//,/ }; do
    [[ $s =~ ^[0-9]+$ ]] || die "$1 expects non-negative integers separated by commas or spaces, got '$2'"
    into+=("$s")
  done
  [[ ${#into[@]} -gt 0 ]] || die "$1 expects at least one seed"
}
seed_list --split-seeds "$SPLITS" SPLIT_LIST
seed_list --train-seeds "$SEEDS" SEED_LIST
IFS=, read -r -a VARIANT_LIST <<< "$VARIANTS"
[[ ${#VARIANT_LIST[@]} -gt 0 ]] || die "--variants expects shipped and/or paper, got '$VARIANTS'"
for v in "${VARIANT_LIST[@]}"; do
  case $v in shipped|paper) ;; *) die "--variants expects a comma list of shipped, paper; got '$v'" ;; esac
done
[[ $JOBS =~ ^[1-9][0-9]*$ ]] || die "--jobs expects a positive integer, got '$JOBS'"
[[ $STRIDE =~ ^[1-9][0-9]*$ ]] || die "--stride expects a positive integer, got '$STRIDE'"
[[ $MIN =~ ^([0-9]+\.?[0-9]*|\.[0-9]+)$ ]] && awk -v m="$MIN" 'BEGIN { exit !(m > 0) }' \
  || die "--minutes expects a number of minutes > 0, got '$MIN'"
[[ $BATCHES =~ ^[0-9]+$ ]] || die "--batches expects a whole number of batches >= 0, got '$BATCHES'"
[[ -x $LAB ]] || die "--lab '$LAB': not an executable (build it: cmake --build --preset release --target tandem-lab)"
# Help texts captured first: `cmd | grep -q` under pipefail fails when grep's early exit
# SIGPIPEs the writer.
lab_help=$("$LAB" --help 2>&1 || true)
grep -q '^  aggregate ' <<< "$lab_help" || die "--lab '$LAB': has no 'aggregate' command, expected a tandem-lab built with tools/lab/cmd_aggregate.cpp"
LAB=$(realpath "$LAB")
if [[ $TABLE_ONLY == 0 ]]; then
  grep -q '^  train ' <<< "$lab_help" || die "--lab '$LAB': has no 'train' command (built without libtorch? tools/deps.sh torch)"
  for v in "${VARIANT_LIST[@]}"; do
    if [[ $v == paper ]] && ! grep -q -- '--paper' <<< "$("$LAB" train --help 2>&1 || true)"; then
      die "--variants paper: '$LAB' train does not accept --paper (its train --help lists no --paper); build a tandem-lab with issue 11 item 3, or run --variants shipped"
    fi
  done
  [[ -f $SYNTH/manifest.csv ]] || die "SYNTH_DIR '$SYNTH': no manifest.csv"
  [[ -f $REAL/manifest.csv ]] || die "REAL_ALL_DIR '$REAL': no manifest.csv"
  [[ -f $CONFIG ]] || die "--config '$CONFIG': no such file"
  SYNTH=$(realpath "$SYNTH") REAL=$(realpath "$REAL") CONFIG=$(realpath "$CONFIG")
fi
mkdir -p "$OUT"
OUT=$(realpath "$OUT")

# The one place that says what each variant trains with (tools/lab/cmd_train.cpp for the
# flags). shipped: docs/results.md "Commands" (synthetic study and real recordings weighted
# 0.5/0.5, the real ones train-only), --max-minutes from --minutes. paper: the paper's own
# procedure (--paper fixes method, init, loss, depth, noise, stage rule) on the paper's kind of
# data, the synthetic dyad study alone.
train_args() {  # $1 = variant, $2 = split seed, $3 = training seed
  local common="--split-seed $2 --seed $3 --threads 1 --quiet --max-minutes $MIN --max-batches $BATCHES"
  case $1 in
    shipped) echo "--data $SYNTH:0.5 --data $REAL:0.5 --train-only --method engel --freeze-linear \
--threshold 0.05 --accel-weight 0.1 --stage-batches 15000 --min-stage-batches 200 $common" ;;
    # The same threshold and stage budget as shipped, so the two differ only in the procedure.
    paper) echo "--data $SYNTH --paper --threshold 0.05 --stage-batches 15000 $common" ;;
  esac
}

run_one() {  # $1 = variant, $2 = split seed, $3 = training seed
  local v=$1 s=$2 t=$3 w=$OUT/$1/split$2_seed$3 t0
  mkdir -p "$w"
  [[ -f $w/eval/results.json ]] && { echo "sweep.sh: $v split$s seed$t: done before, skipped" >&2; return 0; }
  if [[ ! -f $w/train_seconds || ! -f $w/model.tdm ]]; then
    rm -f "$w/model.tdm"
    t0=$SECONDS
    # shellcheck disable=SC2046  # train_args is a word list by design
    "$LAB" train $(train_args "$v" "$s" "$t") --out "$w/model.tdm" $EXTRA > "$w/train.log" 2>&1 \
      || { echo "sweep.sh: training $v split$s seed$t failed, see $w/train.log" >&2; return 1; }
    echo "$((SECONDS - t0))" > "$w/train_seconds"
  fi
  rm -rf "$w/eval.tmp"
  t0=$SECONDS
  "$LAB" eval --data "$SYNTH" --model "$w/model.tdm" --out "$w/eval.tmp" --stride "$STRIDE" \
    --threads 1 --sets "$SETS" --split-seed "$s" --config "$CONFIG" > "$w/eval.log" 2>&1 \
    || { echo "sweep.sh: eval of $v split$s seed$t failed, see $w/eval.log" >&2; return 1; }
  rm -rf "$w/eval"
  mv "$w/eval.tmp" "$w/eval"
  echo "$((SECONDS - t0))" > "$w/eval_seconds"
  echo "sweep.sh: $v split$s seed$t: train $(cat "$w/train_seconds") s, eval $(cat "$w/eval_seconds") s" >&2
}
export SYNTH REAL OUT MIN BATCHES STRIDE SETS CONFIG LAB EXTRA
export -f train_args run_one

T0=$SECONDS
FAILED=0
if [[ $TABLE_ONLY == 0 ]]; then
  for v in "${VARIANT_LIST[@]}"; do for s in "${SPLIT_LIST[@]}"; do for t in "${SEED_LIST[@]}"; do
    echo "$v $s $t"
  done; done; done | xargs -P "$JOBS" -L 1 bash -c 'run_one "$@"' _ || FAILED=1
  echo "sweep.sh: runs: $((SECONDS - T0)) s wall ($JOBS jobs)" >&2
fi
WALL=$((SECONDS - T0))

# Every finished run of the requested grid; a missing one is named, not silently dropped.
specs=() missing=() summary=""
# A field of the trainer's summary line "method=engel batches=N seconds=S ... stages_converged=K
# stopped_by_time=B" (empty when the log has none, e.g. a run trained elsewhere).
field() { sed -n "s/.*[ ^]$1=\([^ ]*\).*/\1/p" <<< " $summary"; }
# The stage that no longer converged (the paper's procedure; the shipped one stops at its cap, "").
failed_stage() { sed -n 's/.*"failed_stage": *\([0-9-]*\).*/\1/p' "$1" 2>/dev/null | head -1; }
echo "variant,run,split_seed,train_seed,train_s,eval_s,batches,stages_converged,stopped_by_time,failed_stage" > "$OUT/runs.csv"
for v in "${VARIANT_LIST[@]}"; do for s in "${SPLIT_LIST[@]}"; do for t in "${SEED_LIST[@]}"; do
  w=$OUT/$v/split${s}_seed$t
  if [[ ! -f $w/eval/results.json ]]; then missing+=("$v/split${s}_seed$t"); continue; fi
  specs+=("$v/split${s}_seed$t=$w/eval/results.json")
  summary=$( { tr '\r' '\n' < "$w/train.log"; } 2>/dev/null | grep -m1 'batches=' || true)
  echo "$v,split${s}_seed$t,$s,$t,$(cat "$w/train_seconds" 2>/dev/null || true),$(cat "$w/eval_seconds" 2>/dev/null || true),$(field batches),$(field stages_converged),$(field stopped_by_time),$(failed_stage "$w/model.train.json")" >> "$OUT/runs.csv"
done; done; done
[[ ${#missing[@]} -eq 0 ]] || echo "sweep.sh: no results for ${missing[*]} (not in the aggregate)" >&2
[[ ${#specs[@]} -gt 0 || $FAILED == 0 ]] || { echo "sweep.sh: no run finished, nothing to aggregate" >&2; exit 1; }
[[ ${#specs[@]} -gt 0 ]] || die "no finished run under '$OUT' for variants $VARIANTS, split seeds $SPLITS, train seeds $SEEDS"

note="tools/sweep.sh: split seeds ${SPLIT_LIST[*]} x training seeds ${SEED_LIST[*]}, variants $VARIANTS, \
--minutes $MIN, eval --stride $STRIDE --sets $SETS; ${#specs[@]} runs aggregated"
[[ $TABLE_ONLY == 1 ]] || note+=", this invocation ${WALL} s wall with $JOBS jobs (runs done before not counted)"
[[ ${#missing[@]} -eq 0 ]] || note+="; missing: ${missing[*]}"
"$LAB" aggregate --out "$OUT" --note "$note" "${specs[@]}" > /dev/null

{
  echo
  echo "## Runs ($OUT/runs.csv)"
  echo
  echo "| variant | run | train s | eval s | batches | stages converged | stopped by time | failed stage |"
  echo "|---|---|---|---|---|---|---|---|"
  tail -n +2 "$OUT/runs.csv" | awk -F, '{ printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $5, $6, $7, $8, $9, ($10 == "" ? "-" : $10) }'
} >> "$OUT/sweep.md"
cat "$OUT/sweep.md"
echo "sweep.sh: wrote $OUT/sweep.json and $OUT/sweep.md" >&2
[[ $FAILED == 0 ]] || { echo "sweep.sh: some runs failed (above); the aggregate holds the others" >&2; exit 1; }
