# Sourced by run_npm_peer.sh: the verdict on a guest run, from the logs in OUT.
# judge_MODE OUT returns 0 when every check passes; JUDGE_WHY lists the failed checks by name,
# JUDGE_DETAIL is a one-line digest of what was measured.
JUDGE_WHY="" JUDGE_DETAIL=""
no() { JUDGE_WHY="$JUDGE_WHY $1"; }
jget() {  # FILE KEY -> the value of the first "KEY": value (strings unquoted)
  grep -o "\"$2\": *[^,}]*" "$1" 2>/dev/null | head -n 1 | sed -e "s/^\"$2\": *//" -e 's/^"//' -e 's/"$//'
}
kv() {  # LINE KEY -> value of KEY=... in LINE
  echo "$1" | tr ' ' '\n' | grep "^$2=" | head -n 1 | cut -d= -f2-
}
span_ms() {  # OUT FROM TO -> ms between two marks of OUT/times
  awk -v a="$2" -v b="$3" '$1 == a { x = $2 } $1 == b { y = $2 } END { if (x && y) print y - x; else print "?" }' "$1/times"
}

# The firmware's master against four JavaScript drives (nodes 1-4).
judge_fw_master() {
  local out=$1 js=$1/js.log n line
  local startup
  startup=$(grep '^tandem: start-up failed' "$out/fw.err" 2>/dev/null | head -n 1)
  [ -z "$startup" ] || no "[firmware ${startup#tandem: }]"
  grep -q '^js-drives FATAL' "$js" && no js_drives_crashed
  grep -q '^js_drives rc=0' "$out/js.rc" 2>/dev/null || no js_drives_rc
  grep -q '^tandem rc=0' "$out/fw.err" || no firmware_rc
  [ -s "$out/fw.json" ] || no no_summary_json
  local faults state trips ticks
  faults=$(jget "$out/fw.json" faults)
  state=$(jget "$out/fw.json" safety_state)
  trips=$(jget "$out/fw.json" watchdog_trips)
  ticks=$(jget "$out/fw.json" ticks)
  [ "$faults" = "[]" ] || no "firmware_faults=$faults"
  [ "$trips" = 0 ] || no "watchdog_trips=$trips"
  [ "${ticks:-0}" -ge 2000 ] 2>/dev/null || no "ticks=$ticks"
  grep -q 'armed' "$out/times" || no not_armed
  local digest=""
  for n in 1 2 3 4; do
    line=$(grep "^js-drive-summary node=$n " "$js" | tail -n 1)
    [ -n "$line" ] || { no "node${n}_no_summary"; continue; }
    # Configured by the master over SDO, each object with the value config/vcan.yaml's kind
    # asks for: mode 9 (cyclic synchronous velocity), heartbeat 10 ms, abort connection 1
    # (fault), error behaviour 1 (no state change), consumer of node 0x7F's heartbeat, 2000 ms.
    # Then the PDO mapping by SDO (CiA 301: PDO invalid, count 0, entries, count, valid) of
    # RPDO1, TPDO1 and TPDO2, as hal/canopen/cia301.hpp documents the mapping.
    local c r t1 t2
    c=$(printf '%02X' "$n")
    r=$(printf '0x%08X' $((0x200 + n))) t1=$(printf '0x%08X' $((0x180 + n))) t2=$(printf '0x%08X' $((0x280 + n)))
    for w in '0x6060:00=0x09' '0x1017:00=0x000A' '0x6007:00=0x0001' '0x1029:01=0x01' \
             '0x1016:01=0x007F07D0' "0x1400:01=0x800002$c" '0x1600:00=0x00' \
             '0x1600:01=0x60400010' '0x1600:02=0x60FF0020' '0x1600:00=0x02' "0x1400:01=$r" \
             '0x1A00:01=0x60410010' '0x1A00:02=0x606C0020' '0x1A00:00=0x02' "0x1800:01=$t1" \
             '0x1A01:01=0x60640020' '0x1A01:00=0x01' "0x1801:01=$t2" \
             "0x1800:01=$(printf '0x%08X' $((0x80000180 + n)))" "0x1801:01=$(printf '0x%08X' $((0x80000280 + n)))"; do
      grep -q "^js-drive-sdo t=[0-9.]* node=$n $w\$" "$js" || no "node${n}_sdo_${w%%=*}"
    done
    [ "$(kv "$line" sdo_aborts)" = 0 ] || no "node${n}_sdo_aborts=$(kv "$line" sdo_aborts)"
    [ "$(kv "$line" boot_ups)" -ge 1 ] 2>/dev/null || no "node${n}_no_boot_up"
    grep -q "^js-drive t=[0-9.]* node=$n nmt=operational" "$js" || no "node${n}_never_operational"
    grep -q "^js-drive t=[0-9.]* node=$n state=operation_enabled" "$js" || no "node${n}_never_enabled"
    # The firmware's target velocities arrived (follow mode under the push asks ~2 rad/s) and
    # the drive's velocity actual followed them (within 10 % on at least 20 SYNCs).
    [ "$(kv "$line" max_abs_target_mradps)" -ge 500 ] 2>/dev/null || no "node${n}_target=$(kv "$line" max_abs_target_mradps)"
    [ "$(kv "$line" followed_syncs)" -ge 20 ] 2>/dev/null || no "node${n}_followed=$(kv "$line" followed_syncs)"
    # The firmware's heartbeat lost while it ran (after its NMT stop at the end the drives
    # rightly time it out, if they live long enough: SIGTERM can wait behind a TCG backlog).
    awk -v n="$n" '$1 == "js-drive" && $3 == "node=" n {
        t = substr($2, 3) + 0
        if ($4 == "nmt=stopped" && !stop) stop = t
        if ($4 == "heartbeat-timeout" && !stop) lost = 1 }
      END { exit lost }' "$js" || no "node${n}_master_heartbeat_lost_while_running"
    digest="$digest n$n:syncs=$(kv "$line" syncs),enabled=$(kv "$line" enabled_syncs),target=$(kv "$line" max_abs_target_mradps),followed=$(kv "$line" followed_syncs)"
  done
  local attempts retried=""
  attempts=$(cat "$out/fw.attempts" 2>/dev/null)
  for n in $(seq 1 $(( ${attempts:-1} - 1 ))); do
    retried="$retried [attempt $n: $(grep '^tandem: start-up failed' "$out/fw.err.$n" | cut -c1-200)]"
  done
  JUDGE_DETAIL="start-ups=${attempts:-?}$retried firmware state=$state ticks=$ticks faults=$faults wd=$trips;$digest; start_to_armed_ms=$(span_ms "$out" js_ready armed) firmware_ms=$(span_ms "$out" js_ready firmware_done)"
  [ -z "$JUDGE_WHY" ]
}

# js_master.js (the `canopen` package as master) against tandem-drive-sim nodes 1 and 2.
judge_js_master() {
  local out=$1 m=$1/jsm.log sim=$1/sim.log n sim_v=""
  grep -q '^js_master rc=0' "$out/jsm.rc" 2>/dev/null || no "js_master_rc=$(cat "$out/jsm.rc" 2>/dev/null)"
  grep -q '^js-master FAIL' "$m" && no "js_master_check:$(grep '^js-master FAIL' "$m" | head -n 3 | sed 's/^js-master FAIL //' | tr ' ' '_' | tr '\n' ',')"
  grep -q '^js-master PASS' "$m" || no js_master_no_pass
  for n in 1 2; do
    # The emulator's own account: enabled by the JavaScript master. Its velocity is printed only
    # at state changes, i.e. when the master disables it and the drive has begun to slow down
    # (how far depends on TCG's delays), so it is reported, not judged: the master judged the
    # velocity by TPDO1 and by an SDO upload of 0x606C while the drive was running.
    grep -q "^drive t=[0-9.]* node=$n .*state=operation.enabled" "$sim" || no "sim_node${n}_never_enabled"
    local v
    v=$(grep "^drive t=[0-9.]* node=$n .*state=switched.on" "$sim" | tail -n 1 | sed -n 's/.*velocity_radps=\([-0-9.e+]*\).*/\1/p')
    sim_v="$sim_v n$n:${v:-?}"
    # What the JavaScript master configured by SDO, as the emulator reports it: the consumer of
    # node 0x7F's heartbeat, 3000 ms (js_master.js kConsumerMs).
    grep -q "^drive-config t=[0-9.]* node=$n consumer=0x007F0BB8 " "$sim" || no "sim_node${n}_consumer_not_configured"
    local s
    s=$(grep "^drive-summary node=$n " "$sim" | tail -n 1)
    [ "$(kv "$s" malformed)" = 0 ] || no "sim_node${n}_malformed=$(kv "$s" malformed)"
    [ "$(kv "$s" rpdos)" -ge 10 ] 2>/dev/null || no "sim_node${n}_rpdos=$(kv "$s" rpdos)"
    [ "$(kv "$s" hb_timeouts)" = 0 ] || no "sim_node${n}_master_heartbeat_lost"
  done
  grep -q '^tandem-drive-sim rc=0' "$sim" || no sim_rc
  JUDGE_DETAIL="$(grep '^js-master PASS\|^js-master summary' "$m" | tail -n 1 | cut -c1-300) sim_velocity_radps_at_disable=[$sim_v ] js_master_ms=$(span_ms "$out" sim_ready js_master_done)"
  [ -z "$JUDGE_WHY" ]
}
