#!/bin/bash
# Runs in the QEMU guest, chrooted into the host's tree (shared read-only; OUT is writable, /tmp
# a tmpfs), vcan0 up. Started by run_npm_peer.sh:  guest.sh MODE BIN NPM_DIR OUT [JS_ARGS [NODE_FLAGS]]
# Writes the logs the host judges (judge.sh) into OUT, and OUT/times (guest uptime in ms at each
# step). Every wait is bounded in time; a guard ends everything after GUARD_S.
mode=$1 bin=$2 npm=$3 share=$4 js_args=${5:-} node_flags=${6:-}
# Logs go to the guest's tmpfs while the processes run (a write to the 9p share is slow enough
# under TCG to delay the peer's SDO answers) and are copied to the share at the end.
out=/tmp/npm_peer_out
mkdir -p $out
here=$(cd "$(dirname "$0")" && pwd)
export NODE_PATH=$npm/node_modules PATH=$bin:/usr/local/bin:/usr/bin:/bin:/usr/sbin:/sbin
GUARD_S=200
# The JavaScript peer starts at a higher priority than the firmware: on a robot each drive has
# its own processor; here both share the guest's vCPUs (one until 18 Dec 2026, two now), and the
# firmware's start-up polls the bus every millisecond, which under TCG delayed the peer's answers
# past the master's 50 ms SDO timeout. Once the firmware is armed the peer goes back to the
# default priority: at -10 on one vCPU it took the 5 ms loop's time (loop_overrun, a 14 s run
# took 97 s of wall time).
now_ms() { awk '{ printf "%d", $1 * 1000 }' /proc/uptime; }
mark() { echo "$1 $(now_ms)" >> "$out/times"; }
wait_line() {  # FILE PATTERN TIMEOUT_MS PID: until FILE has a line matching PATTERN
  local until_ms=$(( $(now_ms) + $3 ))
  while [ "$(now_ms)" -lt $until_ms ]; do
    grep -q "$2" "$1" 2>/dev/null && return 0
    kill -0 "$4" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
PIDS=/tmp/npm_peer.pids  # every process started below, by id, for the guard
: > $PIDS
( sleep $GUARD_S; echo "guard: $GUARD_S s passed, ending the processes $(cat $PIDS)" >> "$out/guard"
  kill -TERM $(cat $PIDS) 2>/dev/null; sleep 3; kill -KILL $(cat $PIDS) 2>/dev/null
  cp -r $out/. "$share/" ) &
GUARD=$!
mark start
case "$mode" in
fw_master)
  cfg=$here/fw_master.yaml
  nice -n -10 node $node_flags "$here/js_drives.js" --can vcan0 --nodes 1,2,3,4 $js_args > "$out/js.log" 2>&1 &
  JS=$!; echo $JS >> $PIDS
  wait_line "$out/js.log" '^js-drives ready' 30000 $JS || echo "js_drives.js not ready within 30 s" >> "$out/js.log"
  mark js_ready
  # One start-up: the master waits can.sdo_timeout_ms (fw_master.yaml: 500 ms) per SDO answer
  # and skips the late acknowledgement of a retried transfer, so a slow JavaScript peer under
  # TCG is no reason to start again. The loop form keeps the attempts file the host reads.
  for attempt in 1; do
    echo $attempt > "$out/fw.attempts"
    tandem-sim run --config "$cfg" --duration 14 --quiet --summary-json "$out/fw.json" > "$out/fw.out" 2> "$out/fw.err" &
    T=$!; echo $T >> $PIDS
    # The operator: arm once the firmware accepts it (it refuses until the drives are up).
    until_ms=$(( $(now_ms) + 90000 ))
    while [ "$(now_ms)" -lt $until_ms ]; do
      tandem-sim ctl --config "$cfg" arm >> "$out/fw.ctl" 2>&1 && { mark armed; renice -n 0 -p $JS > /dev/null; break; }
      kill -0 $T 2>/dev/null || break
      sleep 0.2
    done
    wait $T
    echo "tandem rc=$?" >> "$out/fw.err"
    cp "$out/fw.err" "$out/fw.err.$attempt"
    grep -qE '^tandem: start-up failed: .*SDO.*failed: (no SDO response|unexpected SDO response)' "$out/fw.err" || break
  done
  mark firmware_done
  kill -TERM $JS 2>/dev/null
  wait $JS
  echo "js_drives rc=$?" > "$out/js.rc"
  ;;
js_master)
  tandem-drive-sim --step-ms 2 --can vcan0 --nodes 1,2 > "$out/sim.log" 2>&1 &
  SIM=$!; echo $SIM >> $PIDS
  wait_line "$out/sim.log" '^drive-sim ready' 30000 $SIM || echo "tandem-drive-sim not ready within 30 s" >> "$out/sim.log"
  mark sim_ready
  nice -n -10 node $node_flags "$here/js_master.js" --can vcan0 --nodes 1,2 $js_args > "$out/jsm.log" 2>&1 &
  M=$!; echo $M >> $PIDS
  wait $M
  echo "js_master rc=$?" > "$out/jsm.rc"
  mark js_master_done
  kill -TERM $SIM 2>/dev/null
  wait $SIM
  echo "tandem-drive-sim rc=$?" >> "$out/sim.log"
  ;;
esac
mark end
kill $GUARD 2>/dev/null
cp -r $out/. "$share/"
sync
