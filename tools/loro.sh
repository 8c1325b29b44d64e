#!/usr/bin/env bash
# Leave-one-recording-out on real motion: for every recording (dyad) of the real 'all' data set,
# train on the synthetic study + the other real recordings (weighted sources), evaluate the
# held-out recording alone with `tandem-lab eval --whole`, and write one table.
#
# usage: tools/loro.sh SYNTH_DIR REAL_ALL_DIR OUT_DIR [options]
#   --variant mixed|real|synth|model  mixed: synthetic + the other real recordings (default);
#                               real: the other real recordings only; synth: synthetic only
#                               (one training, every recording evaluated with it); model: no
#                               training, every recording evaluated with --model FILE
#   --model FILE                the model of --variant model (e.g. config/models/default.tdm)
#   --table-only                no training or eval: rebuild the table from OUT_DIR's results
#   --synth-weight W            share of the synthetic source (0.5)
#   --real-weight W             share of the real source (0.5)
#   --minutes M                 wall budget of one training, load excluded (3)
#   --jobs N                    trainings in parallel, --threads 1 each (2)
#   --stride N                  eval window stride (10)
#   --real-train-only           real recordings all train (validation on synthetic only)
#   --lab PATH                  tandem-lab binary (build/release/bin/tandem-lab)
#   --train-args "..."          extra tandem-lab train options (appended)
# Writes OUT_DIR/loro_<variant>.csv and .md; per recording OUT_DIR/<variant>/rec<N>/ holds the
# model, the train log and the eval output. Recordings: the dyads of REAL_ALL_DIR/manifest.csv.
set -euo pipefail

die() { echo "loro.sh: $*" >&2; exit 2; }
[[ $# -ge 3 ]] || die "usage: tools/loro.sh SYNTH_DIR REAL_ALL_DIR OUT_DIR [options] (see the script's header)"
SYNTH=$1 REAL=$2 OUT=$3
shift 3
VARIANT=mixed SW=0.5 RW=0.5 MIN=3 JOBS=2 STRIDE=10 REAL_TO="" EXTRA="" MODEL="" TABLE_ONLY=0
LAB=$(dirname "$0")/../build/release/bin/tandem-lab
while [[ $# -gt 0 ]]; do
  case $1 in
    --variant) VARIANT=$2; shift 2 ;;
    --synth-weight) SW=$2; shift 2 ;;
    --real-weight) RW=$2; shift 2 ;;
    --minutes) MIN=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --stride) STRIDE=$2; shift 2 ;;
    --real-train-only) REAL_TO=--train-only; shift ;;
    --lab) LAB=$2; shift 2 ;;
    --model) MODEL=$2; shift 2 ;;
    --table-only) TABLE_ONLY=1; shift ;;
    --train-args) EXTRA=$2; shift 2 ;;
    *) die "unknown option '$1'" ;;
  esac
done
case $VARIANT in mixed|real|synth|model) ;; *) die "--variant expects mixed, real, synth or model, got '$VARIANT'" ;; esac
[[ $VARIANT != model || -f $MODEL ]] || die "--variant model needs --model FILE (got '$MODEL')"
[[ -x $LAB ]] || die "--lab '$LAB': not an executable"
[[ -f $SYNTH/manifest.csv ]] || [[ $VARIANT == real || $VARIANT == model ]] || die "SYNTH_DIR '$SYNTH': no manifest.csv"
[[ -f $REAL/manifest.csv ]] || die "REAL_ALL_DIR '$REAL': no manifest.csv"
SYNTH=$(realpath "$SYNTH") REAL=$(realpath "$REAL") LAB=$(realpath "$LAB")
# The runtime row's config, by absolute path: the evals must not depend on the caller's cwd
# (run from outside the repository, every eval failed on config/sim.yaml).
CONFIG=$(realpath "$(dirname "$0")/../config/sim.yaml")
mkdir -p "$OUT/$VARIANT"
OUT=$(realpath "$OUT")
export SYNTH REAL OUT VARIANT SW RW MIN STRIDE REAL_TO EXTRA LAB CONFIG

# The settings of the shipped model (docs/results.md), under the per-training budget.
export TRAIN_COMMON="--method engel --freeze-linear --threshold 0.05 --accel-weight 0.1 \
--stage-batches 15000 --min-stage-batches 200 --threads 1 --quiet --max-minutes $MIN"

# One data set per recording: its manifest row, the trials directory linked.
DYADS=$(awk -F, 'NR > 1 && $6 != 1 { print $2 }' "$REAL/manifest.csv" | sort -n -u)
for d in $DYADS; do
  dir=$OUT/data/rec$d
  mkdir -p "$dir"
  awk -F, -v d="$d" 'NR == 1 || $2 == d' "$REAL/manifest.csv" > "$dir/manifest.csv"
  ln -sfn "$REAL/trials" "$dir/trials"
done

one() {  # $1 = held-out dyad, or "all" for the synth variant's single training
  local d=$1 w=$OUT/$VARIANT/rec$1 src
  mkdir -p "$w"
  case $VARIANT in
    mixed) src="--data $SYNTH:$SW --data $REAL:$RW --exclude-dyads $d $REAL_TO" ;;
    real) src="--data $REAL --exclude-dyads $d $REAL_TO" ;;
    synth) src="--data $SYNTH" ;;
  esac
  local t0=$SECONDS
  # shellcheck disable=SC2086
  "$LAB" train $src --out "$w/model.tdm" $TRAIN_COMMON $EXTRA > "$w/train.log" 2>&1 \
    || { echo "loro.sh: training for rec$d failed, see $w/train.log" >&2; return 1; }
  echo "$((SECONDS - t0))" > "$w/train_seconds"
}
evaluate() {  # $1 = held-out dyad, $2 = model
  local w=$OUT/$VARIANT/rec$1
  mkdir -p "$w"
  "$LAB" eval --whole --data "$OUT/data/rec$1" --model "$2" --out "$w/eval" --stride "$STRIDE" \
    --threads 1 --config "$CONFIG" > "$w/eval.log" 2>&1 || { echo "loro.sh: eval of rec$1 failed, see $w/eval.log" >&2; return 1; }
}
export -f one evaluate

T0=$SECONDS
if [[ $TABLE_ONLY == 1 ]]; then
  :
elif [[ $VARIANT == model ]]; then
  for d in $DYADS; do echo "$d"; done | xargs -P "$JOBS" -I{} bash -c "evaluate {} '$(realpath "$MODEL")'"
elif [[ $VARIANT == synth ]]; then
  one all
  for d in $DYADS; do echo "$d"; done | xargs -P "$JOBS" -I{} bash -c "evaluate {} '$OUT/synth/recall/model.tdm'"
else
  for d in $DYADS; do echo "$d"; done |
    xargs -P "$JOBS" -I{} bash -c "one {} && evaluate {} '$OUT/$VARIANT/rec{}/model.tdm'"
fi
echo "loro.sh: $VARIANT: $((SECONDS - T0)) s wall" >&2

# Table: ratio = mse(predictor) / mse(const_vel), mean over h1-50 (ratio of the means, as the
# trainer's metric) and at h10/h25/h50; clean set 'all' and the noisy set's mean h1-50.
python3 - "$OUT" "$VARIANT" "$REAL/manifest.csv" $DYADS <<'EOF'
import csv, re, sys, os
out, variant, manifest, dyads = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
names = {}
for r in csv.DictReader(open(manifest)):
    names.setdefault(r["dyad"], os.path.splitext(os.path.basename(r["file"]))[0])
def table(path):
    rows = list(csv.DictReader(open(path)))
    return {k: [float(r[k]) for r in rows] for k in rows[0] if k != "horizon"}
def windows(log):
    for line in open(log):
        m = re.match(r"all\s+const_vel\s+(\d+)", line)
        if m: return int(m.group(1))
    return 0
preds = None
lines = []
for d in dyads:
    w = f"{out}/{variant}/rec{d}"
    clean, noisy = table(f"{w}/eval/mse_all.csv"), table(f"{w}/eval/mse_all_noise.csv")
    if preds is None:
        preds = [p for p in clean if p != "const_vel"]
    cv = sum(clean["const_vel"][:50]); cvn = sum(noisy["const_vel"][:50])
    row = {"recording": names[d], "dyad": d, "windows": windows(f"{w}/eval.log")}
    for p in preds:
        row[f"{p}_h1-50"] = sum(clean[p][:50]) / cv
        for h in (10, 25, 50):
            row[f"{p}_h{h}"] = clean[p][h - 1] / clean["const_vel"][h - 1]
        row[f"{p}_noise_h1-50"] = sum(noisy[p][:50]) / cvn
    row["const_vel_mse_h1-50"] = cv / 50
    ts = f"{out}/{variant}/rec{'all' if variant == 'synth' else d}/train_seconds"
    row["train_s"] = open(ts).read().strip() if os.path.exists(ts) else ""
    lines.append(row)
keys = list(lines[0].keys())
with open(f"{out}/loro_{variant}.csv", "w", newline="") as f:
    wr = csv.DictWriter(f, fieldnames=keys); wr.writeheader(); wr.writerows(lines)
def fmt(v): return (f"{v:.3g}" if v < 0.01 else f"{v:.3f}") if isinstance(v, float) else str(v)
short = ["recording", "windows"] + [k for k in keys if k.startswith("mlp_float") or k.startswith("mlp_fixed_h1-50")
         or k.startswith("poly8_h1-50") or k.startswith("runtime_h1-50")] + ["const_vel_mse_h1-50", "train_s"]
with open(f"{out}/loro_{variant}.md", "w") as f:
    f.write(f"ratios to constant velocity (< 1: better), variant {variant}\n\n")
    f.write("| " + " | ".join(short) + " |\n|" + "---|" * len(short) + "\n")
    for r in lines: f.write("| " + " | ".join(fmt(r[k]) for k in short) + " |\n")
    import math
    gm = lambda k: math.exp(sum(math.log(r[k]) for r in lines) / len(lines))
    f.write("| geometric mean | " + str(sum(r["windows"] for r in lines)) + " | " +
            " | ".join(fmt(gm(k)) if k not in ("const_vel_mse_h1-50", "train_s") else "" for k in short[2:]) + " |\n")
print(open(f"{out}/loro_{variant}.md").read())
EOF
