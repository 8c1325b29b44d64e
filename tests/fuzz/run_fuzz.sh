#!/bin/bash
# Runs one libFuzzer target from its seeds (tests/fuzz/seeds/<target>, plus generated ones) for
# a number of executions or a time budget, keeping the corpus in WORK/<target>. Prints
# `fuzz <target> runs=N execs_per_s=R corpus=C cov=X ft=Y result=PASS|FAIL`; a crash, leak or
# sanitizer report fails (the reproducer is WORK/<target>/crash-*).
#   tests/fuzz/run_fuzz.sh --bin BUILD/fuzz/bin --target canopen|model_file|config
#                          [--runs N | --seconds S] [--work DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin="" target="" runs=20000 seconds="" work=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --target) target=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    *) echo "run_fuzz.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x "$bin/fuzz_$target" ] || { echo "run_fuzz.sh: $bin/fuzz_$target not built (cmake --preset fuzz)" >&2; exit 2; }
work=${work:-$(mktemp -d)}
mkdir -p "$work"
bin=$(cd "$bin" && pwd) work=$(cd "$work" && pwd)
corpus=$work/$target
mkdir -p "$corpus"
seeds=$here/seeds/$target
[ -d "$seeds" ] || seeds=$here/seeds/model
if [ "$target" = model_file ]; then
  mkdir -p "$work/seeds_model_file"
  "$bin/tandem-fuzz-seeds" "$work/seeds_model_file/reference.tdm"
  seeds=$work/seeds_model_file
fi
log=$work/$target.log
set +e
budget=-runs=$runs
[ -z "$seconds" ] || budget=-max_total_time=$seconds
(cd "$corpus" && "$bin/fuzz_$target" "$budget" -max_len=4096 -print_final_stats=1 \
   -artifact_prefix="$corpus/" "$corpus" "$seeds") > "$log" 2>&1
rc=$?
set -e
stat() { grep -o "^stat::$1: *[0-9]*" "$log" | awk '{print $2}' || true; }
done_line=$(grep -E '^#[0-9]+\s+DONE' "$log" | tail -n 1 || true)
cov=$(echo "$done_line" | grep -o 'cov: [0-9]*' | awk '{print $2}' || true)
ft=$(echo "$done_line" | grep -o 'ft: [0-9]*' | awk '{print $2}' || true)
echo "fuzz $target runs=$(stat number_of_executed_units) execs_per_s=$(stat average_exec_per_sec) corpus=$(ls "$corpus" | grep -vc '^crash-\|^leak-\|^timeout-') cov=${cov:-?} ft=${ft:-?} peak_rss_mb=$(stat peak_rss_mb) result=$([ $rc = 0 ] && echo PASS || echo FAIL)"
if [ $rc != 0 ]; then
  grep -E 'ERROR|SUMMARY|artifact|deadly|error' "$log" | head -n 20 || true
  exit 1
fi
