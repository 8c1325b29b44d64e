#!/bin/bash
# What each part of the firmware process adds to the real-time loop's timing, measured side by
# side with cyclictest (tests/timing/jitter.sh) in interleaved rounds, so that a slow minute of
# this shared host falls on every variant alike:
#   baseline     the jitter.sh config (watchdog timeout widened to 200 periods, telemetry CSV on)
#   watchdog_3   the production watchdog timeout (3 periods: it wakes ~70 times a second)
#   no_watchdog  watchdog.enabled false (no watchdog thread at all)
#   no_log       no telemetry CSV (no writer thread; quantiles from the run's summary)
#   warm_up      loop.warm_up_us 300 (the model read into the cache before each deadline)
#   watchdog_3_pinned  watchdog_3 with the loop pinned to CPU 1, as config/robot.yaml has it
#                (the watchdog thread then stays off that CPU)
#
#   tests/timing/causes.sh [--rounds R] [--seconds N] [--variants "a b ..."] [--tandem PATH]
#
# Prints every run's result line and, per variant, the median over the rounds of: the loop's
# idle wake-up p99, cyclictest's, their ratio, and the tick compute median and p99. Root only.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
rounds=3 seconds=20 variants="baseline watchdog_3 no_watchdog no_log warm_up" extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --variants) variants=$2; shift 2 ;;
    --tandem) extra=(--tandem "$2"); shift 2 ;;
    *) echo "causes.sh: unknown option $1 (expected --rounds R, --seconds N, --variants LIST, --tandem PATH)" >&2; exit 2 ;;
  esac
done
args_of() {
  case "$1" in
    baseline) ;;
    watchdog_3) echo "--set watchdog.missed_periods=3" ;;
    no_watchdog) echo "--set watchdog.enabled=false" ;;
    no_log) echo "--no-log" ;;
    warm_up) echo "--set loop.warm_up_us=300" ;;
    watchdog_3_pinned) echo "--set watchdog.missed_periods=3 --set loop.cpu=1" ;;
    *) echo "causes.sh: unknown variant $1" >&2; exit 2 ;;
  esac
}
for v in $variants; do args_of "$v" > /dev/null; done
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for r in $(seq "$rounds"); do
  for v in $variants; do
    # shellcheck disable=SC2046
    line=$("$here/jitter.sh" --seconds "$seconds" "${extra[@]}" $(args_of "$v") | grep '^idle result ')
    echo "round $r $v ${line#idle result }" | tee -a "$out"
  done
done
echo
printf '%-12s %6s %14s %14s %8s %14s %14s %10s\n' variant runs loop_p99_us cyclic_p99_us ratio compute_med_us compute_p99_us wd_wakeups
for v in $variants; do
  awk -v v="$v" '$3 == v { for (i = 4; i <= NF; i++) { split($i, kv, "="); a[kv[1]] = a[kv[1]] " " kv[2] } n++ }
    function med(s,   x, k, m, i, j, t) { m = split(s, x, " "); for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (x[j] + 0 < x[i] + 0) { t = x[i]; x[i] = x[j]; x[j] = t }
      return m % 2 ? x[(m + 1) / 2] : (x[m / 2] + x[m / 2 + 1]) / 2 }
    END { printf "%-12s %6d %14s %14s %8s %14s %14s %10s   (ratios:%s)\n", v, n, med(a["loop_p99_us"]), med(a["cyclictest_p99_us"]),
      med(a["ratio"]), med(a["compute_median_us"]), med(a["compute_p99_us"]), med(a["watchdog_wakeups"]), a["ratio"] }' "$out"
done
