#!/bin/bash
# Wake-up jitter of the firmware's real-time loop against cyclictest, side by side on this host
# (not in QEMU: TCG timing means nothing).
#
#   tests/timing/jitter.sh [--seconds N] [--load] [--tandem PATH] [--priority P]
#                          [--set SECTION.KEY=VALUE]... [--no-log]
#
# Runs `tandem-sim run --realtime` (sim backend paced by the wall clock, full estimator, SCHED_FIFO
# at P, mlockall, 5 ms period) and `cyclictest -m -p P -i 5000` for the same N seconds at the
# same time, first idle, then (with --load) again next to `stress-ng` on every CPU. Prints
# wake-up latency (median, p99, p99.9, max; us) of both, the ratio of the p99s and the loop's
# tick compute time distribution; the very last line is `p99_ratio=<loop p99 / cyclictest p99>`
# of the last run (the loaded one with --load). Needs root (SCHED_FIFO, mlockall).
# --set changes one key of the measured config (e.g. watchdog.enabled=false, loop.warm_up_us=300)
# and --no-log runs without the telemetry CSV (and its writer thread): the quantiles then come
# from the run's summary (its histogram) instead of the per-tick log; tests/timing/causes.sh
# uses both to measure what each part of the process adds.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
seconds=20 load=0 prio=80 tandem="" nolog=0 sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --set) sets+=("$2"); shift 2 ;;
    --no-log) nolog=1; shift ;;
    --seconds) seconds=$2; shift 2 ;;
    --load) load=1; shift ;;
    --tandem) tandem=$2; shift 2 ;;
    --priority) prio=$2; shift 2 ;;
    *) echo "jitter.sh: unknown option $1 (expected --seconds N, --load, --tandem PATH, --priority P, --set S.K=V, --no-log)" >&2; exit 2 ;;
  esac
done
if [ -z "$tandem" ]; then
  for c in "${TANDEM_BIN:-}" "$root/build/release/bin/tandem-sim" $(ls -t "$root"/build/*/bin/tandem-sim 2>/dev/null); do
    [ -n "$c" ] && [ -x "$c" ] && { tandem=$c; break; }
  done
fi
[ -x "${tandem:-}" ] || { echo "jitter.sh: no tandem-sim binary (build it, or pass --tandem PATH)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "jitter.sh: cyclictest missing (apt-get install rt-tests)" >&2; exit 1; }
[ $load = 0 ] || command -v stress-ng >/dev/null || { echo "jitter.sh: stress-ng missing (apt-get install stress-ng)" >&2; exit 1; }
period_us=5000
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The firmware config: config/sim.yaml with the real-time settings this measurement is about.
# The watchdog and the data-age limits are widened so that one host stall (this machine is
# shared and virtualised: both programs see 20-30 ms stalls) does not end the loop's run early
# with a safe stop; the CANopen master's own 35 ms heartbeat timeout still applies.
sed -e 's/^\(  missed_periods:\).*/\1 200/' \
    -e 's/^\(  max_joint_age_ms:\).*/\1 500/' \
    -e 's/^\(  max_base_age_ms:\).*/\1 500/' \
    -e 's/^\(  max_tpdo_age_ms:\).*/\1 500/' \
    -e 's/^\(  max_consecutive_overruns:\).*/\1 100000/' \
    -e 's/^\(  realtime:\).*/\1 required/' \
    -e "s/^\(  sched_fifo_priority:\).*/\1 $prio/" \
    -e 's/^\(  lock_memory:\).*/\1 true/' \
    -e 's/^\(  on_full:\).*/\1 drop/' \
    -e 's/^\(  status_period_s:\).*/\1 0/' \
    "$root/config/sim.yaml" > "$work/rt.yaml"
for kv in "${sets[@]}"; do  # SECTION.KEY=VALUE: the key's line inside its section, which must exist
  python3 - "$work/rt.yaml" "$kv" <<'PY' || exit 2
import re, sys
path, kv = sys.argv[1], sys.argv[2]
m = re.fullmatch(r"([a-z_]+)\.([a-z_]+)=(.*)", kv)
if not m:
    sys.exit(f"jitter.sh: --set {kv}: expected SECTION.KEY=VALUE")
section, key, value = m.groups()
lines = open(path).read().split("\n")
inside = False
for i, line in enumerate(lines):
    if re.match(r"^[a-z_]+:", line):
        inside = line.startswith(section + ":")
    elif inside and re.match(rf"^  {key}:", line):
        lines[i] = f"  {key}: {value}"
        break
else:
    sys.exit(f"jitter.sh: --set {kv}: no key '{key}' in section '{section}' of config/sim.yaml")
open(path, "w").write("\n".join(lines))
PY
done

# quantiles FILE -> "median p99 p99.9 max" of the numbers in FILE (one per line)
quantiles() {
  sort -g "$1" | awk '{ v[NR] = $1 } END {
    if (NR == 0) { print "0 0 0 0"; exit }
    q[1] = 0.5; q[2] = 0.99; q[3] = 0.999
    for (i = 1; i <= 3; i++) { k = int(q[i] * NR + 0.999999); if (k < 1) k = 1; if (k > NR) k = NR; printf "%.1f ", v[k] }
    printf "%.1f\n", v[NR] }'
}

run_once() {  # LABEL
  local label=$1 loadpid=""
  if [ "$label" = load ]; then
    stress-ng --cpu "$(nproc)" --io 1 --vm 1 --vm-bytes 256M --timeout $((seconds + 10))s --quiet &
    loadpid=$!
    sleep 2
  fi
  cyclictest -m -t1 -p "$prio" -i $period_us -D "${seconds}s" -q -h 20000 > "$work/cyc.$label.txt" 2>&1 &
  local cpid=$!
  local logarg=(--log "$work/loop.$label.csv")
  [ $nolog = 0 ] || logarg=()
  "$tandem" run --config "$work/rt.yaml" --realtime --duration "$seconds" --quiet \
    "${logarg[@]}" --summary-json "$work/loop.$label.json" > "$work/loop.$label.out" 2>&1 || true
  # A run that ends in a safety fault (e.g. the watchdog after a long stall) still measured
  # every tick it ran; only a run without a log (or summary) is an error.
  [ -s "$work/loop.$label.json" ] && { [ $nolog = 1 ] || [ -s "$work/loop.$label.csv" ]; } ||
    { echo "jitter.sh: tandem run failed:"; cat "$work/loop.$label.out"; exit 1; }
  wait $cpid || true
  [ -z "$loadpid" ] || { kill $loadpid 2>/dev/null || true; wait $loadpid 2>/dev/null || true; }

  # Loop: per-tick wake-up latency and the previous tick's compute time from the telemetry CSV.
  if [ $nolog = 0 ]; then
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "wakeup_latency_us") w = i; if ($i == "prev_compute_us") c = i }; next }
           { print $w > "'"$work/w.$label"'"; if (NR > 2) print $c > "'"$work/c.$label"'" }' "$work/loop.$label.csv"
  fi
  # cyclictest histogram: "<us> <count>" lines (1 us bins), overflows reported separately.
  awk '/^[0-9]+[ \t]+[0-9]+/ { for (i = 0; i < $2; i++) print $1 + 0 }' "$work/cyc.$label.txt" > "$work/y.$label"
  local cmax; cmax=$(awk '/# Max Latencies/ { print $4 + 0 }' "$work/cyc.$label.txt")
  read -r cm cp99 cp999 _ < <(quantiles "$work/y.$label")
  local ln cn; cn=$(wc -l < "$work/y.$label")
  if [ $nolog = 0 ]; then
    read -r lm lp99 lp999 lmax < <(quantiles "$work/w.$label")
    read -r tm tp99 tp999 tmax < <(quantiles "$work/c.$label")
    ln=$(wc -l < "$work/w.$label")
  else  # the summary's histograms: median, p99 and max only
    read -r lm lp99 lmax tm tp99 tmax ln < <(python3 -c '
import json, sys
s = json.load(open(sys.argv[1])); w, c = s["wakeup_latency_us"], s["tick_compute_us"]
print(w["median"], w["p99"], w["max"], c["median"], c["p99"], c["max"], s["ticks"])' "$work/loop.$label.json")
    lp999="-" tp999="-"
  fi
  ratio=$(awk -v a="$lp99" -v b="$cp99" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "inf" }')
  local pct; pct=$(awk -v a="$tp99" -v p=$period_us 'BEGIN { printf "%.2f", 100 * a / p }')
  printf '%-5s %-22s %8s %8s %8s %8s %8s\n' "$label" "wake-up latency (us)" median p99 p99.9 max samples
  printf '%-5s %-22s %8s %8s %8s %8s %8s\n' "" "tandem loop" "$lm" "$lp99" "$lp999" "$lmax" "$ln"
  printf '%-5s %-22s %8s %8s %8s %8s %8s\n' "" "cyclictest" "$cm" "$cp99" "$cp999" "${cmax:-?}" "$cn"
  printf '%-5s %-22s %8s %8s %8s %8s\n' "" "tick compute (us)" "$tm" "$tp99" "$tp999" "$tmax"
  echo "$label p99_ratio=$ratio (goal <= 1.2) tick_compute_p99=${pct}% of the ${period_us} us period (goal < 5%)"
  echo "$label loop: $(grep -E '^  ticks|^  safety' "$work/loop.$label.out" | tr -s ' ' | tr '\n' ';')"
  local wakeups; wakeups=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["watchdog_stop"]["wakeups"])' "$work/loop.$label.json")
  echo "$label result loop_p99_us=$lp99 cyclictest_p99_us=$cp99 ratio=$ratio compute_median_us=$tm compute_p99_us=$tp99 compute_p99_pct=$pct watchdog_wakeups=$wakeups"
}

echo "jitter.sh: $tandem, ${seconds}s per run, SCHED_FIFO $prio, mlockall, period ${period_us} us, $(nproc) CPUs, $(uname -r)"
run_once idle
[ $load = 0 ] || run_once load
echo "p99_ratio=$ratio"
