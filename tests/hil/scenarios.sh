#!/bin/sh
# Runs inside the QEMU guest (busybox ash), vcan0 up. One `HIL-RESULT NAME PASS|FAIL detail`
# line per scenario; logs of a failed scenario follow it on the console.
# Scenarios: nominal, drive_killed, emcy, fault_statusword, flood, controller_killed,
# error_frames, link_down (see docs in tests/hil/run_hil.sh and the issue).
PATH=/bin:/sbin:/usr/bin:/usr/sbin
L=/tmp/hil
mkdir -p $L
ONLY="$1"

result() {  # NAME OK DETAIL LOGS...
  name=$1; ok=$2; detail=$3; shift 3
  if [ "$ok" = 1 ]; then echo "HIL-RESULT $name PASS $detail"; else
    echo "HIL-RESULT $name FAIL $detail"
    for f in "$@"; do echo "---- $f"; tail -n 25 "$f"; done
  fi
}

start_drives() {  # PREFIX: one process for the four drives (TCG has little CPU to spare)
  tandem-drive-sim --step-ms 2 --can vcan0 --nodes 1,2,3,4 > $L/$1.d.log 2>&1 &
  DRIVES=$!
}
stop_drives() {
  kill -TERM $DRIVES 2>/dev/null
  wait $DRIVES 2>/dev/null
}
field() {  # FILE LINE-PREFIX KEY -> value of KEY=... on the last line starting with prefix
  grep "^$2" "$1" | tail -n 1 | tr ' ' '\n' | grep "^$3=" | head -n 1 | cut -d= -f2
}
# TCG stalls the guest for tens of ms (150 ms seen with ctest -j2 on a loaded host): widened
# timeouts (the firmware's are 35 ms / 100 ms / 3 ticks).
HB_MS=300
# The guest cannot hold 5 ms under TCG on a shared 2-core host (ticks are skipped, counted by
# the master): the SYNC period check allows a median up to 2 periods; the count must match
# what the master sent within 2 %.
SYNC_TOL=1.0
MOPT="--heartbeat-timeout-ms $HB_MS --consumer-ms 600 --stale-ticks 30"
want() { [ -z "$ONLY" ] || [ "$ONLY" = "$1" ]; }

# ---------------------------------------------------------------------------- nominal (10 s)
if want nominal; then
  candump -L vcan0 > $L/nominal.can 2>&1 &
  DUMP=$!
  start_drives nominal
  tandem-hil-master $MOPT --can vcan0 --duration 10 > $L/nominal.m.log 2>&1
  echo "master rc=$?" >> $L/nominal.m.log
  sleep 0.2
  kill $DUMP; wait $DUMP 2>/dev/null
  stop_drives
  # The capture includes the shutdown; the master's own SYNC count is the reference.
  syncs=$(field $L/nominal.m.log 'master-summary ' syncs)
  res=$(field $L/nominal.m.log 'master-summary ' result)
  fbad=$(field $L/nominal.m.log 'master-summary ' follow_bad)
  fsam=$(field $L/nominal.m.log 'master-summary ' follow_samples)
  tandem-candump-check $L/nominal.can --expect-syncs "${syncs:-0}" --sync-tolerance $SYNC_TOL --expect-count-tolerance 0.02 > $L/nominal.check 2>&1
  chk=$?
  grep '^check' $L/nominal.check
  # Following as the master sees it: at most 5 % of samples off by > 0.5 rad/s (a TCG stall
  # skips ticks, and the command of the skipped ticks is never applied).
  ok=0; [ "$res" = ok ] && [ $chk = 0 ] && [ "${fsam:-0}" -gt 1000 ] && \
    [ $(( ${fbad:-99999} * 20 )) -le "${fsam:-0}" ] && ok=1
  result nominal $ok "master=$res syncs=$syncs follow_bad=$fbad/$fsam candump_check_rc=$chk" \
    $L/nominal.m.log $L/nominal.check $L/nominal.d.log
fi

# ------------------------------------------------- a drive process killed (SIGKILL at 2 s)
if want drive_killed; then
  # Node 2 in its own process so that it can be killed alone.
  tandem-drive-sim --step-ms 2 --can vcan0 --nodes 1,3,4 > $L/killed.d.log 2>&1 &
  DRIVES=$!
  tandem-drive-sim --step-ms 2 --can vcan0 --nodes 2 > $L/killed.d2.log 2>&1 &
  D2=$!
  tandem-hil-master $MOPT --can vcan0 --duration 4 > $L/killed.m.log 2>&1 &
  M=$!
  sleep 2.5
  kill -KILL $D2
  wait $M
  stop_drives
  line=$(grep 'safe-stop' $L/killed.m.log | head -n 1)
  age=$(echo "$line" | tr ' ' '\n' | grep '^since_last_tpdo_ms=' | cut -d= -f2)
  ok=0
  echo "$line" | grep -q 'node=2' && [ -n "$age" ] && [ "$age" -le $((HB_MS + 50)) ] && ok=1
  result drive_killed $ok "[$line] limit_ms=$((HB_MS + 50))" $L/killed.m.log
fi

# Injection at 2.5 s into a 4 s run; the master must latch a safe stop with the expected reason.
inject_scenario() {  # NAME EXPECTED-REASON FRAME REPEAT
  start_drives $1
  tandem-hil-master $MOPT --can vcan0 --duration 4 > $L/$1.m.log 2>&1 &
  M=$!
  sleep 2.5
  i=0
  while [ $i -lt $4 ]; do cansend vcan0 $3; i=$((i + 1)); done
  wait $M
  stop_drives
  line=$(grep 'safe-stop' $L/$1.m.log | head -n 1)
  res=$(field $L/$1.m.log 'master-summary ' result)
  ok=0
  echo "$line" | grep -q "reason=$2" && [ "$res" = safe_stop ] && ok=1
  result $1 $ok "[$line] latched=$res" $L/$1.m.log
}
# EMCY over-current (0x2310, error register 0x01) from node 2.
want emcy && inject_scenario emcy 'drive_emcy node=2 code=0x2310 class=current' 082#1023010000000000 1
# Statusword 0x0008 (fault), velocity 0, forged as node 3's TPDO1 several times so that it lands
# between the drive's own TPDO and the master's next read at least once.
want fault_statusword && inject_scenario fault_statusword 'drive_fault node=3 statusword=0x0008' 183#080000000000 5

# ------------------------------------------------- bus flood on other ids with cangen (6 s)
if want flood; then
  candump -L vcan0,080:7FF > $L/flood.sync.can 2>&1 &
  DUMP=$!
  candump -L vcan0,6A0:7FF > $L/flood.ids.can 2>&1 &
  DUMPF=$!
  start_drives flood
  tandem-hil-master $MOPT --can vcan0 --duration 6 > $L/flood.m.log 2>&1 &
  M=$!
  sleep 1.5
  cangen vcan0 -g 0 -i -I 6A0 -L 8 -D i -n 20000 > $L/flood.gen.log 2>&1 &
  G=$!
  wait $M
  kill $G 2>/dev/null; wait $G 2>/dev/null
  sleep 0.2
  kill $DUMP $DUMPF; wait $DUMP $DUMPF 2>/dev/null
  stop_drives
  nflood=$(grep -c ' 6A0#' $L/flood.ids.can)
  t1=$(head -n 1 $L/flood.ids.can | cut -d'(' -f2 | cut -d')' -f1)
  t2=$(tail -n 1 $L/flood.ids.can | cut -d'(' -f2 | cut -d')' -f1)
  rate=$(awk -v n="$nflood" -v a="$t1" -v b="$t2" 'BEGIN { if (b > a) printf "%.0f", n / (b - a); else print 0 }')
  syncs=$(field $L/flood.m.log 'master-summary ' syncs)
  dropped=$(field $L/flood.m.log 'master-summary ' tx_dropped)
  res=$(field $L/flood.m.log 'master-summary ' result)
  captured=$(grep -c ' 080#$' $L/flood.sync.can)
  tandem-candump-check $L/flood.sync.can --nodes "" --sync-tolerance $SYNC_TOL --expect-count-tolerance 0.02 > $L/flood.check 2>&1
  period=$(grep 'check sync_period' $L/flood.check)
  # The capture also holds the 4 shutdown SYNCs of the master.
  ok=0
  [ "$res" = ok ] && [ $((captured - 4 + dropped)) -eq "$syncs" ] && echo "$period" | grep -q PASS && \
    [ "$nflood" -ge 5000 ] && ok=1
  result flood $ok "flood_frames=$nflood flood_rate_fps=$rate master=$res syncs_sent=$syncs syncs_captured=$((captured - 4)) tx_dropped=$dropped [$period]" \
    $L/flood.m.log $L/flood.check
fi

# ------------------------------------------- controller SIGKILL: drives stop on their own
if want controller_killed; then
  start_drives ckill
  tandem-hil-master $MOPT --can vcan0 --duration 10 > $L/ckill.m.log 2>&1 &
  M=$!
  sleep 3
  kill -KILL $M
  wait $M 2>/dev/null
  sleep 1.5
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
  result controller_killed $ok "$detail" $L/ckill.m.log $L/ckill.d.log
fi

# ----------------------------------- error frames injected with cansend (error flag set)
if want error_frames; then
  start_drives err
  tandem-hil-master $MOPT --can vcan0 --duration 5 > $L/err.m.log 2>&1 &
  M=$!
  sleep 2
  cansend vcan0 20000004#0008000000000000   # controller: tx error warning
  sleep 0.5
  cansend vcan0 20000040#0000000000000000   # bus-off
  sleep 0.5
  cansend vcan0 20000100#0000000000000000   # restarted
  wait $M
  sleep 0.3
  stop_drives
  w=$(grep -c 'bus-event .*to=error_warning' $L/err.m.log)
  b=$(grep -c 'bus-event .*to=bus_off' $L/err.m.log)
  r=$(grep -c 'bus-event .*from=bus_off to=error_active classes=restarted' $L/err.m.log)
  line=$(grep 'safe-stop' $L/err.m.log | head -n 1)
  efr=$(field $L/err.m.log 'master-summary ' error_frames)
  ds=$(field $L/err.d.log 'drive-summary node=1 ' state)
  ok=0
  [ "$w" -ge 1 ] && [ "$b" -ge 1 ] && [ "$r" -ge 1 ] && [ "$efr" = 3 ] && \
    echo "$line" | grep -q 'reason=bus_bus_off' && ok=1
  result error_frames $ok "warning=$w bus_off=$b restarted=$r error_frames=$efr [$line] drive1=$ds" $L/err.m.log
fi
# ------------------------------- interface down and up again: detected, safe stop, recovery logged
if want link_down; then
  start_drives link
  tandem-hil-master $MOPT --can vcan0 --duration 4 > $L/link.m.log 2>&1 &
  M=$!
  sleep 2
  ip link set vcan0 down
  sleep 0.5
  ip link set vcan0 up
  wait $M
  stop_drives
  d=$(grep -c 'bus-event .*kind=link_down .*to=down' $L/link.m.log)
  u=$(grep -c 'bus-event .*kind=link_up from=down to=error_active' $L/link.m.log)
  line=$(grep 'safe-stop' $L/link.m.log | head -n 1)
  ok=0
  [ "$d" -ge 1 ] && [ "$u" -ge 1 ] && echo "$line" | grep -q 'reason=bus_down' && ok=1
  result link_down $ok "link_down=$d link_up=$u [$line]" $L/link.m.log
fi
echo "HIL-DONE"
