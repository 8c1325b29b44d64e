#!/bin/sh
# Runs inside the QEMU guest (busybox ash), vcan0 up, cwd /. The controller is the firmware:
#   tandem-sim run --config config/vcan-tcg.yaml --duration S --summary-json FILE --quiet
# (the firmware with the socketcan backend's simulated arms, $FW below; arms_can runs the
# production `tandem` with the arms on CAN)
# (config/vcan.yaml with its timing tolerances widened for TCG, see run_hil.sh; the nominal
# scenario runs config/vcan-tcg-push.yaml, the same plus a scripted hil_push). Each scenario
# judges the run by its summary JSON (safety state, faults by name and tick, watchdog trips,
# ticks), the firmware's stderr (bus events, SYNC and drop counters) and, where timing or frames
# matter, a candump capture decoded independently (tandem-candump-check).
# One `HIL-RESULT NAME PASS|FAIL detail` line per scenario; logs of a failed one follow it.
# Scenarios: nominal, drive_killed, heartbeat_lost, emcy, fault_statusword, flood,
# controller_killed, error_frames, error_storm, link_down, operator, sigstop, panel, arms_can,
# joint_lost, joint_emcy, joint_frozen, task_{forward,lateral_left,rotate_ccw}_{follow,intent}.
PATH=/bin:/sbin:/usr/bin:/usr/sbin
L=/tmp/hil
mkdir -p $L
ONLY="$1"
CFG=config/vcan-tcg.yaml
# The firmware binary: these configs keep the socketcan backend's simulated arms (arms.source:
# simulated), which only tandem-sim has (the production `tandem` links no simulation code and
# refuses them); arms_can runs the production `tandem` with every joint on CAN.
FW=tandem-sim
key() { sed -n "s/^ *$1: *\([0-9]*\).*/\1/p" $CFG | head -n 1; }
# The limits the reactions are judged against, as the firmware reads them.
TPDO_AGE_MS=$(key max_tpdo_age_ms)
CONSUMER_MS=$(( $(key master_heartbeat_ms) * $(key missed_heartbeats) ))
# Slack for a reaction measured on the capture: one period plus a TCG stall of the loop.
SLACK_MS=300
# The guest does not hold 5 ms under TCG on a shared 2-core host (late ticks skip periods, the
# firmware counts them): the SYNC period check allows a median up to 2 periods; the SYNC count
# must match the firmware's own counter within 2 %.
SYNC_TOL=1.0

result() {  # NAME OK DETAIL LOGS...
  name=$1; ok=$2; detail=$3; shift 3
  kill $TIMER 2>/dev/null
  if [ "$ok" = 1 ]; then echo "HIL-RESULT $name PASS $detail"; else
    echo "HIL-RESULT $name FAIL $detail"
    for f in "$@"; do echo "---- $f"; tail -n 25 "$f"; done
  fi
}
# Guest uptime in ms: every wait below is bounded in time, not in iterations (under TCG one
# `tandem ctl` call can take most of a second, so 300 tries were once 5 minutes and the whole
# guest ran out of time with its logs).
now_ms() { awk '{ printf "%d", $1 * 1000 }' /proc/uptime; }
# Each scenario runs under a timer (SCENARIO_S): when it fires it reports the scenario as failed
# with every log the scenario wrote, then ends the scenario's processes so the script goes on.
SCENARIO_S=150
# Scenarios that run only when named (--only A,B); none now. The four with the arms on CAN
# were here while the guest had one vCPU (see arms_can's header).
EXPLICIT_ONLY=""
want() {
  if [ -z "$ONLY" ]; then
    case " $EXPLICIT_ONLY " in *" $1 "*) return 1 ;; esac
  else
    case ",$ONLY," in *",$1,"*) ;; *) return 1 ;; esac  # --only A,B,...
  fi
  touch $L/.scenario_start
  ( sleep $SCENARIO_S
    echo "HIL-RESULT $1 FAIL timeout after ${SCENARIO_S} s; its logs:"
    for f in $(find $L -type f -newer $L/.scenario_start); do echo "---- $f"; tail -n 40 "$f"; done
    ps
    pkill -TERM -f tandem; pkill -TERM candump; sleep 3; pkill -KILL -f tandem; pkill -KILL candump ) &
  TIMER=$!
  return 0
}

start_drives() {  # LOG [NODES [ARGS...]]: one process for the drives (TCG has little CPU to spare)
  log=$1; nodes=${2:-1,2,3,4}; shift; [ $# -gt 0 ] && shift
  tandem-drive-sim --step-ms 2 --can vcan0 --nodes $nodes "$@" > $log 2>&1 &
  DRIVES=$!
}
stop_drives() {
  kill -TERM $DRIVES 2>/dev/null
  wait $DRIVES 2>/dev/null
}
tandem_bg() {  # PREFIX DURATION_S [CONFIG]: the firmware in the background, armed; $T is its pid
  $FW run --config ${3:-$CFG} --duration $2 --quiet --summary-json $L/$1.json > $L/$1.out 2> $L/$1.err &
  T=$!
  arm_firmware $1 ${3:-$CFG}
}
# The operator: `tandem ctl arm` on the control socket until the firmware accepts it (it refuses
# while the drives boot and the checks do not pass yet). Every answer goes to PREFIX.ctl.
arm_firmware() {  # PREFIX CONFIG (30 s)
  until_ms=$(( $(now_ms) + 30000 ))
  while [ $(now_ms) -lt $until_ms ]; do
    $FW ctl --config $2 arm >> $L/$1.ctl 2>&1 && return 0
    kill -0 $T 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
tandem_wait() {  # PREFIX
  wait $T
  echo "tandem rc=$?" >> $L/$1.err
}
running() {  # DRIVE-LOGS...: wait (up to 20 s) until the firmware ($T) enabled all four drives
  until_ms=$(( $(now_ms) + 20000 ))
  while [ $(now_ms) -lt $until_ms ]; do
    [ "$(cat "$@" | grep 'state=operation enabled' | cut -d' ' -f3 | sort -u | wc -l)" -ge 4 ] && return 0
    kill -0 $T 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
# The firmware's status on its control socket until the reply holds SUBSTRING (30 s); the last
# reply is in PREFIX.status.
until_status() {  # PREFIX CONFIG SUBSTRING (gives up at once when the firmware $T is gone)
  until_ms=$(( $(now_ms) + 30000 ))
  while [ $(now_ms) -lt $until_ms ]; do
    $FW ctl --config $2 status > $L/$1.status 2>&1 && grep -q "$3" $L/$1.status && return 0
    kill -0 $T 2>/dev/null || { echo "firmware exited" >> $L/$1.status; return 1; }
    sleep 0.1
  done
  echo "gave up after 30 s waiting for '$3'" >> $L/$1.status
  return 1
}
# A failed check of a scenario: ok=0, its name added to $why.
no() { ok=0; why="$why $1"; }
jget() {  # FILE KEY -> the value of "KEY": value (strings unquoted)
  grep "^  \"$2\": " "$1" | head -n 1 | sed -e "s/^  \"$2\": //" -e 's/,$//' -e 's/^"//' -e 's/"$//'
}
faults() {  # FILE -> one fault per line ("name[index]=value @tick")
  jget "$1" faults | sed -e 's/^\[//' -e 's/\]$//' | tr ',' '\n' | sed -e 's/^ *"//' -e 's/"$//' | grep .
}
first_fault() { faults "$1" | head -n 1; }
fault_tick() { echo "$1" | sed 's/.*@//'; }
field() {  # FILE LINE-PREFIX KEY -> value of KEY=... on the last line starting with prefix
  grep "^$2" "$1" | tail -n 1 | tr ' ' '\n' | grep "^$3=" | head -n 1 | cut -d= -f2
}
counters() { field $L/$1.err 'socketcan vcan0: syncs=' $2; }  # PREFIX KEY (firmware stderr)
statms() {  # FILE KEY STAT -> that statistic of a timing object, in ms
  jget "$1" "$2" | sed -n "s/.*\"$3\": \([0-9.e+]*\).*/\1/p" | awk '{ printf "%.1f", $1 / 1000 }'
}
maxms() { jget "$1" "$2" | sed -n 's/.*"max": \([0-9.e+]*\).*/\1/p' | awk '{ printf "%.0f", $1 / 1000 }'; }
summary() {  # PREFIX -> one-line digest of the run for the result detail
  j=$L/$1.json
  echo "state=$(jget $j safety_state) ticks=$(jget $j ticks) wd=$(jget $j watchdog_trips) wake_max_ms=$(maxms $j wakeup_latency_us) tick_max_ms=$(maxms $j tick_compute_us) tick_p50/p99_ms=$(statms $j tick_compute_us median)/$(statms $j tick_compute_us p99) overruns=$(jget $j overruns) skipped=$(jget $j skipped_periods) first=[$(first_fault $j)]"
}

# ---------------------------------------------------- nominal (10 s, pushed from 3 s to 9 s)
if want nominal; then
  candump -L vcan0 > $L/nominal.can 2>&1 &
  DUMP=$!
  start_drives $L/nominal.d.log
  # With the scripted push (hil_push, see run_hil.sh): the wheels must turn and follow.
  tandem_bg nominal 10 config/vcan-tcg-push.yaml
  tandem_wait nominal
  sleep 0.2
  kill $DUMP; wait $DUMP 2>/dev/null
  stop_drives
  syncs=$(counters nominal syncs)
  ticks=$(jget $L/nominal.json ticks)
  tandem-candump-check $L/nominal.can --expect-syncs "${syncs:-0}" --sync-tolerance $SYNC_TOL \
    --expect-count-tolerance 0.02 --min-target-mradps 100 > $L/nominal.check 2>&1
  chk=$?
  grep '^check' $L/nominal.check
  # A 10 s run is 2000 ticks plus the stop ramp; every tick sends one SYNC, shutdown four more.
  ok=0
  [ "$(jget $L/nominal.json safety_state)" = safe_stop ] && [ -z "$(faults $L/nominal.json)" ] && \
    [ "$(jget $L/nominal.json watchdog_trips)" = 0 ] && [ "${ticks:-0}" -ge 2000 ] && \
    [ "$syncs" = $((ticks + 4)) ] && grep -q 'tandem rc=0' $L/nominal.err && [ $chk = 0 ] && ok=1
  result nominal $ok "$(summary nominal) syncs=$syncs candump_check_rc=$chk" \
    $L/nominal.err $L/nominal.json $L/nominal.check $L/nominal.d.log
fi

# Judges a run whose first faulting tick must hold a fault of node NODE (wheel index NODE-1) with
# one of the names (a wheel-level fault such as base_data_stale may come with it), no fault of
# another drive, and a reaction within LIMIT_MS of the node's last frame of KIND (any|heartbeat)
# on the capture.
silence_check() {  # NAME PREFIX NODE NAMES-REGEX LIMIT_MS KIND
  name=$1; shift
  f=$(first_fault $L/$1.json); tick=$(fault_tick "$f")
  idx=$((100 + $2 - 1))
  tandem-candump-check $L/$1.can --nodes "" --fault-tick "${tick:-0}" --silent-node $2 \
    --silent-kind $5 --max-latency-ms $4 > $L/$1.check 2>&1
  lat=$(grep 'check stop_latency' $L/$1.check)
  others=$(faults $L/$1.json | grep '\[10[0-3]\]' | grep -v "\[$idx\]" | head -n 1)
  ok=0
  faults $L/$1.json | grep "@$tick\$" | grep -qE "^($3)\[$idx\]" && [ -z "$others" ] && \
    [ "$(jget $L/$1.json safety_state)" = fault ] && echo "$lat" | grep -q PASS && ok=1
  result $name $ok "$(summary $1) other_drive_faults=[$others] [$lat]" $L/$1.err $L/$1.json $L/$1.check
}

# ------------------------------------------------- a drive process killed (SIGKILL, running)
if want drive_killed; then
  candump -L vcan0 > $L/killed.can 2>&1 &
  DUMP=$!
  # Node 2 in its own process so that it can be killed alone.
  start_drives $L/killed.d.log 1,3,4
  tandem-drive-sim --step-ms 2 --can vcan0 --nodes 2 > $L/killed.d2.log 2>&1 &
  D2=$!
  tandem_bg killed 10
  running $L/killed.d.log $L/killed.d2.log && sleep 1
  kill -KILL $D2
  tandem_wait killed
  kill $DUMP; wait $DUMP 2>/dev/null
  stop_drives
  # A silent drive is caught by its TPDO age first, its heartbeat by the consumer time later.
  silence_check drive_killed killed 2 'drive_tpdo_stale|drive_heartbeat_lost' $((TPDO_AGE_MS + SLACK_MS)) any
fi

# ------------------------------ a drive's heartbeat stops (its PDOs go on): the heartbeat check
if want heartbeat_lost; then
  candump -L vcan0 > $L/hb.can 2>&1 &
  DUMP=$!
  # The emulator's fault schedule counts from its own start: late enough for the firmware to be
  # running under TCG (checked: the first fault must come from node 3's heartbeat).
  start_drives $L/hb.d.log 1,2,3,4 --fault noheartbeat:3@6
  tandem_bg hb 12
  tandem_wait hb
  kill $DUMP; wait $DUMP 2>/dev/null
  stop_drives
  silence_check heartbeat_lost hb 3 'drive_heartbeat_lost' $((CONSUMER_MS + SLACK_MS)) heartbeat
fi

# Injection 1 s after the drives are enabled; the first fault must be the injected one, by name.
inject_scenario() {  # NAME EXPECTED-FIRST-FAULT FRAME REPEAT
  start_drives $L/$1.d.log
  tandem_bg $1 8
  running $L/$1.d.log && sleep 1
  i=0
  while [ $i -lt $4 ]; do cansend vcan0 $3; i=$((i + 1)); done
  tandem_wait $1
  stop_drives
  f=$(first_fault $L/$1.json)
  ok=0
  echo "$f" | grep -q "^$2 @" && [ "$(jget $L/$1.json safety_state)" = fault ] && \
    grep -q 'tandem rc=1' $L/$1.err && ok=1
  result $1 $ok "$(summary $1) expected=[$2]" $L/$1.err $L/$1.json
}
# EMCY over-current (0x2310 = 8976, error register 0x01) from node 2.
want emcy && inject_scenario emcy 'drive_emcy\[101\]=8976' 082#1023010000000000 1
# Statusword 0x0008 (fault), velocity 0, forged as node 3's TPDO1 several times so that it lands
# between the drive's own TPDO and the firmware's next read at least once.
want fault_statusword && inject_scenario fault_statusword 'drive_fault\[102\]=8' 183#080000000000 5

# ------------------------------------------------- bus flood on other ids with cangen (8 s)
# cangen -g 0 -p 10 writes as fast as vcan0 takes frames and polls when the socket's queue is
# full, for the whole run (about 25 000 frames/s in the guest, three times what a saturated
# 1 Mbit/s bus carries). With -i instead of -p it counted refused writes as sent and spent its
# frames in a fraction of a second. candump -d counts what its own socket dropped; the flood's
# size is what it captured plus that.
if want flood; then
  candump -L vcan0,080:7FF,77F:7FF > $L/flood.sync.can 2>&1 &
  DUMP=$!
  candump -d -L vcan0,6A0:7FF > $L/flood.ids.can 2>&1 &
  DUMPF=$!
  start_drives $L/flood.d.log
  tandem_bg flood 8
  running $L/flood.d.log
  cangen vcan0 -g 0 -p 10 -I 6A0 -L 8 -D i > $L/flood.gen.log 2>&1 &
  G=$!
  tandem_wait flood
  kill $G 2>/dev/null; wait $G 2>/dev/null
  sleep 0.2
  kill $DUMP $DUMPF; wait $DUMP $DUMPF 2>/dev/null
  stop_drives
  ncap=$(grep -c ' 6A0#' $L/flood.ids.can)
  ndrop=$(grep -o 'total drops [0-9]*' $L/flood.ids.can | tail -n 1 | cut -d' ' -f3)
  nflood=$((ncap + ${ndrop:-0}))
  t1=$(grep ' 6A0#' $L/flood.ids.can | head -n 1 | cut -d'(' -f2 | cut -d')' -f1)
  t2=$(grep ' 6A0#' $L/flood.ids.can | tail -n 1 | cut -d'(' -f2 | cut -d')' -f1)
  span=$(awk -v a="$t1" -v b="$t2" 'BEGIN { printf "%.1f", (b > a) ? b - a : 0 }')
  rate=$(awk -v n="$nflood" -v a="$t1" -v b="$t2" 'BEGIN { if (b > a) printf "%.0f", n / (b - a); else print 0 }')
  syncs=$(counters flood syncs); dropped=$(counters flood tx_dropped); txf=$(counters flood tx_failed)
  captured=$(grep -c ' 080#$' $L/flood.sync.can)
  tandem-candump-check $L/flood.sync.can --nodes "" --sync-tolerance $SYNC_TOL > $L/flood.check 2>&1
  crc=$?
  period=$(grep 'check sync_period' $L/flood.check)
  # Every SYNC the firmware counted is on the bus, or counted as dropped by the bus; its SYNC and
  # heartbeat keep their periods; the flood lasted most of the run.
  ok=0
  [ "$(jget $L/flood.json safety_state)" = safe_stop ] && [ -z "$(faults $L/flood.json)" ] && \
    [ "${captured:-0}" -le "${syncs:-0}" ] && [ $((captured + dropped)) -ge "${syncs:-1}" ] && \
    [ $crc = 0 ] && [ "$nflood" -ge 20000 ] && \
    awk -v s="$span" 'BEGIN { exit !(s >= 4.0) }' && ok=1
  result flood $ok "flood_frames=$nflood (captured=$ncap candump_dropped=${ndrop:-0}) flood_s=$span flood_rate_fps=$rate $(summary flood) syncs_sent=$syncs syncs_captured=$captured tx_dropped=$dropped tx_failed=$txf [$period] [$(grep 'check master_heartbeat' $L/flood.check)]" \
    $L/flood.err $L/flood.json $L/flood.check
fi

# ------------------------------------------- controller SIGKILL: drives stop on their own
if want controller_killed; then
  start_drives $L/ckill.d.log
  tandem_bg ckill 20
  running $L/ckill.d.log && sleep 1
  kill -KILL $T
  wait $T 2>/dev/null
  sleep $(( (CONSUMER_MS + 1999) / 1000 + 1 ))
  stop_drives
  ok=1; detail=""
  for n in 1 2 3 4; do
    f=$L/ckill.d.log; p="drive-summary node=$n "
    st=$(field $f "$p" state); v=$(field $f "$p" velocity_radps)
    hb=$(field $f "$p" hb_timeouts); e=$(field $f "$p" emcy)
    detail="$detail n$n:$st/$e/v=$v/hb=$hb"
    [ "$st" = fault ] && [ "$e" = 0x8130 ] && [ "${hb:-0}" -ge 1 ] || ok=0
    case "$v" in 0.0000|-0.0000) ;; *) ok=0 ;; esac
  done
  grep -q 'state=operation enabled' $L/ckill.d.log || ok=0
  result controller_killed $ok "$detail" $L/ckill.err $L/ckill.d.log
fi

# ----------------------------------- error frames injected with cansend (error flag set)
if want error_frames; then
  start_drives $L/err.d.log
  tandem_bg err 8
  running $L/err.d.log && sleep 1
  cansend vcan0 20000004#0008000000000000   # controller: tx error warning
  sleep 0.3
  cansend vcan0 20000040#0000000000000000   # bus-off
  sleep 0.2
  cansend vcan0 20000100#0000000000000000   # restarted
  tandem_wait err
  stop_drives
  w=$(grep -c '^socketcan vcan0: state_changed .*-> error_warning' $L/err.err)
  b=$(grep -c '^socketcan vcan0: state_changed .*-> bus_off' $L/err.err)
  r=$(grep -c '^socketcan vcan0: state_changed bus_off -> error_active (restarted' $L/err.err)
  efr=$(counters err error_frames)
  f=$(first_fault $L/err.json)
  ok=0
  # Bus-off: the wheel read fails, which the safety monitor latches once running.
  [ "$w" -ge 1 ] && [ "$b" -ge 1 ] && [ "$r" -ge 1 ] && [ "$efr" = 3 ] && \
    echo "$f" | grep -q '^base_read_failed @' && [ "$(jget $L/err.json safety_state)" = fault ] && ok=1
  result error_frames $ok "warning=$w bus_off=$b restarted=$r error_frames=$efr $(summary err)" $L/err.err $L/err.json
fi

# ------------- an error-frame storm (tandem-can-storm: 20000 bit-error frames as fast as vcan0
# takes them) while the drives run: every receive() stops at its error-frame budget, so a tick's
# work stays bounded; what the budget left for later is counted (error_budget_hits).
if want error_storm; then
  start_drives $L/storm.d.log
  tandem_bg storm 10
  running $L/storm.d.log && sleep 1
  tandem-can-storm vcan0 20000 > $L/storm.gen.log 2>&1
  tandem_wait storm
  stop_drives
  efr=$(counters storm error_frames); hits=$(counters storm error_budget_hits)
  tmax=$(maxms $L/storm.json tick_compute_us)
  ok=1; why=""
  grep -q '^storm sent=20000 ' $L/storm.gen.log || no storm_not_sent
  [ "${efr:-0}" -ge 1000 ] || no "error_frames_${efr}"
  [ "${hits:-0}" -ge 1 ] || no "no_budget_hits"
  # TCG: a nominal tick takes up to ~50 ms here; a tick draining the storm unbounded would not.
  [ "${tmax:-9999}" -le 250 ] || no "tick_max_${tmax}ms"
  [ "$(jget $L/storm.json watchdog_trips)" = 0 ] || no watchdog
  [ -z "$(faults $L/storm.json)" ] || no "faults"
  grep -q 'tandem rc=0' $L/storm.err || no rc
  result error_storm $ok "$(cat $L/storm.gen.log) error_frames=$efr error_budget_hits=$hits $(summary storm) failed=[$why]" \
    $L/storm.err $L/storm.json $L/storm.gen.log
fi

# ------------------------------- interface down and up again: detected, safe stop, recovery logged
if want link_down; then
  start_drives $L/link.d.log
  tandem_bg link 8
  running $L/link.d.log && sleep 1
  ip link set vcan0 down
  sleep 0.5
  ip link set vcan0 up
  tandem_wait link
  stop_drives
  d=$(grep -c '^socketcan vcan0: link_down .*-> down' $L/link.err)
  u=$(grep -c '^socketcan vcan0: link_up down -> error_active' $L/link.err)
  f=$(first_fault $L/link.json)
  ok=0
  [ "$d" = 1 ] && [ "$u" = 1 ] && echo "$f" | grep -q '^base_read_failed @' && \
    [ "$(jget $L/link.json safety_state)" = fault ] && ok=1
  result link_down $ok "link_down=$d link_up=$u tx_failed=$(counters link tx_failed) $(summary link)" $L/link.err $L/link.json
fi
# ----------------------- the operator through the control socket: arm, disarm, e-stop, reset
if want operator; then
  start_drives $L/op.d.log
  $FW run --config $CFG --duration 30 --quiet --summary-json $L/op.json > $L/op.out 2> $L/op.err &
  T=$!
  ctl() { $FW ctl --config $CFG "$@" >> $L/op.ctl 2>&1; }
  enabled() { grep "node=$1 .*state=operation enabled" $L/op.d.log | wc -l; }
  ok=1; why=""
  until_status op $CFG 'state=ready' || no ready
  sleep 2
  [ "$(grep -c 'state=operation enabled' $L/op.d.log)" = 0 ] || no enabled_before_arm
  arm_firmware op $CFG || no arm
  running $L/op.d.log || no drives_enabled
  ctl disarm || no disarm
  until_status op $CFG 'state=ready' || no ready_after_disarm
  sleep 0.5
  for n in 1 2 3 4; do
    last=$(grep "^drive .*node=$n " $L/op.d.log | tail -n 1)
    echo "$last" | grep -q 'state=operation enabled' && no "node${n}_still_enabled"
  done
  ctl estop || no estop
  until_status op $CFG 'first_fault=operator_estop' || no estop_latched
  until_status op $CFG 'safety=fault' || no estop_stop_complete
  ctl arm && no arm_accepted_in_fault
  ctl reset || no reset
  until_status op $CFG 'state=ready' || no ready_after_reset
  arm_firmware op $CFG || no rearm
  sleep 1
  for n in 1 2 3 4; do [ "$(enabled $n)" -ge 2 ] || no "node${n}_not_reenabled"; done
  kill -TERM $T
  wait $T; rc=$?
  stop_drives
  [ $rc = 0 ] || no "rc=$rc"
  grep -q '"faults_cleared": \["operator_estop @' $L/op.json || no faults_cleared
  grep -q '"operator": {"input": "socket", "arms": 2, "disarms": 1, "resets": 1, "estops": 1' $L/op.json || no operator_counts
  [ "$(jget $L/op.json safety_state)" = safe_stop ] || no final_state
  result operator $ok "$(summary op) failed=[$why] enabled_n1=$(enabled 1)" $L/op.ctl $L/op.err $L/op.json $L/op.d.log
fi
# ------------- the firmware frozen (SIGSTOP, all its threads) while the wheels turn: who stops
# the drives and when. Nothing in the process can act, so it must be the drives' own heartbeat
# consumer (EMCY 0x8130, then the reaction the master configured: 0x6007 fault) within the
# consumer time (can.master_heartbeat_ms x master_loss_reaction.missed_heartbeats) of the last frame the
# firmware sent. After SIGCONT the firmware finds them in fault and never re-enables them.
if want sigstop; then
  candump -L vcan0 > $L/stop.can 2>&1 &
  DUMP=$!
  start_drives $L/stop.d.log
  tandem_bg stop 30 config/vcan-tcg-sigstop.yaml
  running $L/stop.d.log && sleep 5   # the push (from 3 s) has the wheels turning
  dmesg -c > /dev/null 2>&1          # the kernel log from here on is this scenario's
  stopped_at=$(cut -d' ' -f1 /proc/uptime)
  kill -STOP $T
  sleep $(( CONSUMER_MS / 1000 + 2 ))
  kill -CONT $T
  sleep 2
  kill -TERM $T
  tandem_wait stop
  sleep 0.2
  kill $DUMP; wait $DUMP 2>/dev/null
  stop_drives
  # Times from the capture: the firmware's last SYNC before the first heartbeat-loss EMCY, and
  # every drive's EMCY 0x8130 (payload 30 81 ...).
  emcy=$(grep -E ' 08[1-4]#3081' $L/stop.can | head -n 1 | cut -d'(' -f2 | cut -d')' -f1)
  last_sync=$(awk -v e="${emcy:-0}" -F'[()]' '$3 ~ / 080#/ && $2 + 0 < e + 0 { t = $2 } END { print t }' $L/stop.can)
  n_emcy=$(grep -E ' 08[1-4]#3081' $L/stop.can | cut -d' ' -f3 | cut -d'#' -f1 | sort -u | wc -l)
  lat=$(awk -v a="${last_sync:-0}" -v b="${emcy:-0}" 'BEGIN { printf "%.0f", (b - a) * 1000 }')
  ok=1; why=""
  [ -n "$emcy" ] || no no_emcy
  [ "$n_emcy" = 4 ] || no "emcy_from_${n_emcy}_drives"
  [ "${lat:-99999}" -le $((CONSUMER_MS + SLACK_MS)) ] || no "latency_${lat}ms"
  for n in 1 2 3 4; do
    st=$(field $L/stop.d.log "drive-summary node=$n " state); v=$(field $L/stop.d.log "drive-summary node=$n " velocity_radps)
    [ "$st" = fault ] || no "node${n}_$st"
    case "$v" in 0.0000|-0.0000) ;; *) no "node${n}_v=$v" ;; esac
    # Enabled once (the arm), never again after the drop-out.
    [ "$(grep -c "node=$n .*state=operation enabled" $L/stop.d.log)" = 1 ] || no "node${n}_reenabled"
  done
  [ "$(jget $L/stop.json safety_state)" = fault ] || no "state_$(jget $L/stop.json safety_state)"
  # The next layer: the kernel's watchdog (softdog, 3 s), no longer fed once the process stopped.
  # It fires within (3 - 3/4, 3] s of the stop (the last feed came up to a quarter before it).
  dmesg > $L/stop.dmesg 2>&1
  fired=$(sed -n 's/^\[ *\([0-9.]*\)\] softdog: Triggered - Reboot ignored.*/\1/p' $L/stop.dmesg | head -n 1)
  wd_ms=$(awk -v a="$stopped_at" -v b="${fired:-0}" 'BEGIN { printf "%.0f", (b - a) * 1000 }')
  [ -n "$fired" ] || no no_softdog
  [ "${wd_ms:-0}" -ge $((2250 - SLACK_MS)) ] && [ "${wd_ms:-99999}" -le $((3000 + SLACK_MS)) ] || no "softdog_${wd_ms}ms"
  dev_feeds=$(sed -n 's/.*"watchdog_device": {[^}]*"feeds": \([0-9]*\).*/\1/p' $L/stop.json)
  dev_withheld=$(sed -n 's/.*"watchdog_device": {[^}]*"withheld": \([0-9]*\).*/\1/p' $L/stop.json)
  [ "${dev_feeds:-0}" -ge 2 ] || no "device_feeds_${dev_feeds}"
  [ "${dev_withheld:-0}" -ge 1 ] || no "device_withheld_${dev_withheld}"
  result sigstop $ok "stopped_by=drive_heartbeat_consumer latency_ms=$lat limit_ms=$((CONSUMER_MS + SLACK_MS)) emcy_drives=$n_emcy softdog_ms=$wd_ms device_feeds=$dev_feeds withheld=$dev_withheld $(summary stop) failed=[$why]" \
    $L/stop.err $L/stop.json $L/stop.d.log $L/stop.dmesg
fi
# ------------------ the operator's panel on the bus (CiA 401-style node 10, served by a second
# tandem-drive-sim that reads its buttons from a file): arm, e-stop, reset, dead-man, a lost panel.
if want panel; then
  P=config/vcan-tcg-panel.yaml
  echo 3 > $L/panel.in  # e-stop released (bit 0), enable held (bit 1)
  start_drives $L/pan.d.log
  tandem-drive-sim --step-ms 2 --can vcan0 --panel 10 --panel-file $L/panel.in > $L/pan.p.log 2>&1 &
  PANEL=$!
  $FW run --config $P --duration 60 --quiet --summary-json $L/pan.json > $L/pan.out 2> $L/pan.err &
  T=$!
  press() { echo $((3 | $1)) > $L/panel.in; sleep 0.4; echo 3 > $L/panel.in; sleep 0.4; }  # BIT
  enables() { grep -c 'state=operation enabled' $L/pan.d.log; }
  ok=1; why=""
  until_status pan $P 'state=ready' || no ready
  [ "$(enables)" = 0 ] || no enabled_before_arm
  press 4
  running $L/pan.d.log || no arm_button
  echo 2 > $L/panel.in  # e-stop pressed: the NC contact opens
  until_status pan $P 'first_fault=operator_estop' || no estop
  # Reset only once the e-stop's ramp is over (the firmware refuses it mid-ramp, and says so).
  until_status pan $P 'safety=fault' || no estop_stop_complete
  echo 3 > $L/panel.in
  press 8
  until_status pan $P 'state=ready' || no reset_button
  press 4
  until_status pan $P 'state=armed' || no rearm
  echo 1 > $L/panel.in  # enable released: the dead-man disarms
  until_status pan $P 'state=ready' || no deadman
  echo 3 > $L/panel.in
  press 4
  until_status pan $P 'state=armed' || no arm_after_deadman
  kill -KILL $PANEL; wait $PANEL 2>/dev/null
  until_status pan $P 'state=fault' || no panel_lost
  kill -TERM $T
  wait $T
  stop_drives
  grep -q 'operator_input_lost' $L/pan.json || no no_input_lost_fault
  grep -q '"faults_cleared": \["operator_estop @' $L/pan.json || no faults_cleared
  grep -q '"arms": 3, "disarms": 0, "resets": 1' $L/pan.json || no operator_counts
  [ "$(enables)" -ge 12 ] || no "enables=$(enables)"
  result panel $ok "$(summary pan) enables=$(enables) failed=[$why]" $L/pan.err $L/pan.json $L/pan.p.log $L/pan.status
fi
. /bin/scenarios_robot.sh  # arms_can, joint_*, task_*: every drive on CAN
echo "HIL-DONE"
