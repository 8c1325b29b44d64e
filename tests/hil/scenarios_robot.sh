#!/bin/sh
# The scenarios with every drive on CAN (sourced by tests/hil/scenarios.sh, in the guest as
# /bin/scenarios_robot.sh, with its helpers and variables): the production `tandem` on
# config/robot-tcg.yaml (config/robot.yaml for the guest, tests/hil/run_hil.sh) against the
# whole simulated robot on vcan0-2: arms_can, the three joint faults, and the six tasks with the
# table and the human leader on the drive side.
# ---------------------------------------------------- arms_can (12 s, arms on CAN, pushed 3-9 s)
# The robot's layout: wheels on vcan0, each arm's 7 joints CiA 402 drives on vcan1 / vcan2 in
# cyclic synchronous torque, gravity compensation computed by the firmware, the joints' plant
# (gravity and a 2.5 N forward push on each gripper, tandem-drive-sim --push) on the drives' side.
# (5 N asked up to 10 rad/s of the wheels: their emulated velocity loop, 30 ms lag behind a
# 40 rad/s^2 ramp, was > 0.5 rad/s off its target in 5.2 % of the samples once, over the
# follow check's 5 %; the nominal scenario's push asks ~2 rad/s.)
# Every joint and wheel must be enabled, the push must turn the wheels (follow mode), and the
# run must end in a safe stop without a fault.
# All 18 drives start, get configured (PDO mapping by SDO) and enabled over the three buses. What
# it took (issue 12): the monitor's joint effort check (max_effort_nm, the interaction proxy)
# tripped on s1 right after the joints enabled. The HAL's effort is the drives' torque actual
# minus the model's gravity, and in the enabling cycle the torque actual (TPDO2) still is the
# braked 0 while the statusword (TPDO1) says enabled: the HAL now takes the effort only from a
# TPDO2 sampled after the power change (CanopenArmJoints::torque_measured). And the drive side
# ran behind: one tandem-drive-sim for 18 nodes fell 0.1-0.6 s behind its frames under TCG and,
# once behind, handled a whole backlog at one instant (several SYNCs answered with no motion
# and 0 N m between them). Now frames are handled in the order and at the time of their kernel
# stamps, one process per bus (arms: plant step 5 ms), and the firmware's loop runs at
# SCHED_FIFO 80 as on the robot (run_hil.sh): lag p99 ~15-90 ms per process on a quiet host.
# drive_lag in the result line is p99/max ms per process (wheels, left arm, right arm) and
# guest_idle what the guest had left (one vCPU: 6-26 %; two: 32-62 %): this scenario needed most of
# a host core. On a host loaded by other work (load average >= ~5 on 2 cores) the arms' drives
# fell 0.3-0.6 s behind and the run failed (arm oscillation: gripper displacement, follow).
# The robot on its three buses and the production firmware for DURATION s: one drive process
# per bus (the wheels, each arm), stepped every 5 ms (the SYNC period), so that a bus's frames
# are not queued behind the other buses' in one process on the guest's one vCPU. Extra
# tandem-drive-sim arguments per arm (a --fault). Sets $idle: the guest's idle share over the run
# (the one vCPU: what was left for the drives to catch up).
# --coalesce-us 500: a drive process woken by a frame waits 0.5 ms for the rest of the burst
# (the firmware writes SYNC and 7 RPDOs per arm bus in one go) and handles it in one pass, not
# one wake-up per frame: measured 18 Dec 2026, arms_can on a quiet host, the arms' drive lag p99
# 452 / 383 ms -> 35 / 30 ms; with a busy loop beside QEMU arms_can failed before and passed
# after (guest 12 % idle). The 0.5 ms are well inside the 5 ms a drive has to answer a SYNC.
arms_run() {  # PREFIX DURATION_S "LEFT_ARGS" "RIGHT_ARGS"
  candump -L vcan0 > $L/$1.can 2>&1 &
  DUMP=$!
  tandem-drive-sim --coalesce-us 500 --step-ms 5 --can vcan0 --nodes 1,2,3,4 > $L/$1.d.log 2>&1 &
  DRIVES=$!
  tandem-drive-sim --coalesce-us 500 --step-ms 5 --plant-step-ms 5 --joint-bus vcan1:11,12,13,14,15,16,17 \
    --joint-arm left --push 2.5,0,0@3-9:0.5 $3 > $L/$1.dl.log 2>&1 &
  DRIVES_L=$!
  tandem-drive-sim --coalesce-us 500 --step-ms 5 --plant-step-ms 5 --joint-bus vcan2:21,22,23,24,25,26,27 \
    --joint-arm right --push 2.5,0,0@3-9:0.5 $4 > $L/$1.dr.log 2>&1 &
  DRIVES_R=$!
  # The firmware's NMT reset must find them listening.
  until_ms=$(( $(now_ms) + 10000 ))
  while [ "$(cat $L/$1.d.log $L/$1.dl.log $L/$1.dr.log | grep -c '^drive-sim ready')" -lt 3 ] &&
        [ $(now_ms) -lt $until_ms ]; do sleep 0.1; done
  FW=tandem  # the production firmware: the arms on CAN, no simulation in the process
  cpu0=$(head -n 1 /proc/stat)
  tandem_bg $1 $2 config/robot-tcg.yaml
  tandem_wait $1
  cpu1=$(head -n 1 /proc/stat)
  idle=$(echo "$cpu0 $cpu1" | awk '{ t0 = 0; for (i = 2; i <= 11; i++) t0 += $i;
    t1 = 0; for (i = 13; i <= 22; i++) t1 += $i; printf "%d", 100 * ($16 - $5) / (t1 - t0) }')
  FW=tandem-sim
  sleep 0.2
  kill $DUMP; wait $DUMP 2>/dev/null
  stop_drives
  kill -TERM $DRIVES_L $DRIVES_R 2>/dev/null
  wait $DRIVES_L $DRIVES_R 2>/dev/null
}
# One attempt: sets ok, why and detail.
arms_can_once() {
  ok=1; why=""
  arms_run arms 12 "" ""
  syncs=$(counters arms syncs)
  tandem-candump-check $L/arms.can --expect-syncs "${syncs:-0}" --sync-tolerance $SYNC_TOL \
    --expect-count-tolerance 0.02 --min-target-mradps 100 > $L/arms.check 2>&1 || no wheels_did_not_follow
  joints=$(cat $L/arms.dl.log $L/arms.dr.log | grep '^joint ' | grep 'state=operation enabled' | sed 's/.* node=\([0-9]*\).*/\1/' | sort -u | wc -l)
  [ "$joints" = 14 ] || no "joints_enabled=$joints"
  [ "$(jget $L/arms.json safety_state)" = safe_stop ] || no state
  [ -z "$(faults $L/arms.json)" ] || no faults
  [ "$(jget $L/arms.json watchdog_trips)" = 0 ] || no watchdog
  grep -q 'tandem rc=0' $L/arms.err || no rc
  grep -q 'socketcan vcan1: arm bus syncs=' $L/arms.err || no arm_bus_summary
  # Per wheel: samples off their target by > 0.5 rad/s / samples (<= 5 % passes) @ largest target.
  fol=$(grep '^check follow' $L/arms.check | sed 's/.*samples=\([0-9]*\) over_0.5radps=\([0-9]*\) max_target_mradps=\([0-9]*\).*/\2\/\1@\3/' | tr '\n' ' ')
  # How far behind its frames the drive side ran (drive-sim-lag of each process).
  lag=$(grep -h '^drive-sim-lag' $L/arms.d*.log | sed 's/.*p99_ms=\([0-9]*\) max_ms=\([0-9.]*\).*/\1\/\2/' | tr '\n' ' ')
  detail="$(summary arms) joints_enabled=$joints $(grep -h 'arm bus' $L/arms.err | sed 's/.*\(vcan[12]\): arm bus syncs=\([0-9]*\).*torque_saturations=\([0-9]*\).*/\1:syncs=\2,sat=\3/' | tr '\n' ' ')drive_lag_p99/max_ms=[${lag% }] guest_idle=${idle}% follow=[${fol% }] failed=[$why]"
}
# The run is only a test of the firmware while the guest has CPU left: the firmware's loop
# runs at SCHED_FIFO, so on a starved vCPU (TCG on a slower host) the drive processes fall
# 0.2-0.5 s behind their frames and the arms oscillate. Measured 17 Dec 2026 on this machine
# with the guest's one vCPU of then: passed with the guest 13-30 % idle (drive lag p99 11-72
# ms) on a quiet host; on a ~30 % slower host the guest was 1-6 % idle and it failed in 5 of 6
# attempts. With two vCPUs (run_hil.sh) the guest stays 54-62 % idle here (32-41 % with a busy
# loop beside QEMU) and it passed every time, so it is in the default run again. A failed
# attempt with the guest under 10 % idle is reported in the result and run once more; a
# second failure fails the scenario.
if want arms_can; then
  arms_can_once
  if [ "$ok" = 0 ] && [ "${idle:-100}" -lt 10 ]; then
    first="starved_attempt=[$detail] "
    for f in $L/arms.*; do mv "$f" "$f.attempt1"; done
    arms_can_once
    detail="$first$detail"
  fi
  result arms_can $ok "$detail" \
    $L/arms.err $L/arms.json $L/arms.check $L/arms.ctl $L/arms.d.log $L/arms.dl.log $L/arms.dr.log
fi
# ------------------------------------- joint faults (arms_can's robot, a joint fault at 6 s)
# Mid-push, one joint drive: killed (no frames in or out), an EMCY over-current, or its encoder
# frozen (position held, velocity 0, heartbeat and PDOs alive). The first latched fault must
# name it (the regex), the run must end in the fault state without a watchdog trip. Under TCG
# the ages are widened (max_joint_age_ms 1000, run_hil.sh), so a killed joint shows as its
# arm's data stale after ~1 s, before the also widened heartbeat consumer; the frozen encoder
# is caught once the push has moved the joint enough to change the grip span by 1 cm.
# Their verdict needs the same room as arms_can's: on a starved guest the arms oscillate and
# can latch a fault before the injection (a check that asked the firmware for its tick at the
# injection, through `tandem ctl status`, found the first faults before it in all three; that
# call itself takes up to ~1 s there, so it bounds the injection only loosely). On the quiet
# host (20:46-20:57, guest 13-30 % idle) the first faults came where the injection puts them:
# the EMCY at ticks 691-813, the lost drive 1 s (the widened age) later at 999-1047, the
# frozen encoder 3-4 s later at 1311-1538, while arms_can had no fault at all.
arms_fault() {  # NAME "LEFT_ARGS" "RIGHT_ARGS" FIRST-FAULT-REGEX
  arms_run $1 10 "$2" "$3"
  f=$(first_fault $L/$1.json)
  ok=0
  echo "$f" | grep -Eq "^($4) @" && [ "$(jget $L/$1.json safety_state)" = fault ] && \
    [ "$(jget $L/$1.json watchdog_trips)" = 0 ] && ok=1
  result $1 $ok "$(summary $1) expected=[$4] guest_idle=${idle}%" $L/$1.err $L/$1.json $L/$1.dl.log $L/$1.dr.log
}
want joint_lost && arms_fault joint_lost "" "--fault kill:23@6" 'drive_heartbeat_lost\[9\]=[^ ]*|joint_data_stale\[7\]=[^ ]*'
want joint_emcy && arms_fault joint_emcy "--fault emcy:12:8976@6" "" 'drive_emcy\[1\]=8976|drive_fault\[1\]=[0-9]*'
want joint_frozen && arms_fault joint_frozen "--fault freeze:12@6" "" 'grip_span_inconsistent'
# ------------------------------------------ real tasks over CAN: the table and the human leader
# The whole robot in ONE drive process, because the world couples both arms and the base
# (app/sim/drive_sim_world.hpp): the four wheels, the 14 joints, and the table the grippers hold
# with the simulated human leading the dyad-motion task on the far end. Once every drive is
# enabled the table is placed in the grippers and settled (in slices between the drive loop's
# passes: at once it stalled the buses 1.25 s under TCG, docs/timing.md) and the human waits 3 s (the arms take its
# weight, the operator arms the firmware), then walks the task. The firmware is the production
# `tandem` on config/robot.yaml (robot-tcg.yaml: run_hil.sh), in follow or intent mode (the
# intent runs use the constant-velocity predictor: the MLP is slower than the period under TCG;
# the lockstep closed-loop tests cover it), until the drive side reports the plan done (1 s
# after its end), then SIGTERM. Judged as tests/app/test_closed_loop.cpp judges a run: no
# fault and no watchdog trip, the firmware's rms interaction force in (0, 40) N, intent ticks
# in intent mode; from the drive side's ground truth the goal within 5 cm and 0.05 rad, the rms
# base velocity error under 0.2 m/s and the base at rest at the end (< 1 cm/s), judged 2 s
# after the plan's end where the lockstep test takes 1 s: the first run of forward in intent
# mode here still moved at 1.7 cm/s after 1 s (the lockstep run of the same task, seed and
# predictor: 0.8 cm/s), with the loop's TCG wake-up delays and the coarser drive-side steps
# (5 ms) in between, not separated.
task_run() {  # NAME TASK MODE
  tandem-drive-sim --coalesce-us 500 --step-ms 5 --plant-step-ms 5 --can vcan0 --nodes 1,2,3,4 \
    --joint-bus vcan1:11,12,13,14,15,16,17 --joint-bus vcan2:21,22,23,24,25,26,27 \
    --world $2 --world-seed 1 --world-lead-in 3 --world-settle 2 $TASK_DRIVE_ARGS > $L/$1.d.log 2>&1 &
  DRIVES=$!
  until_ms=$(( $(now_ms) + 10000 ))
  while ! grep -q '^drive-sim ready' $L/$1.d.log && [ $(now_ms) -lt $until_ms ]; do sleep 0.1; done
  FW=tandem
  cpu0=$(head -n 1 /proc/stat)
  $FW run --config config/robot-tcg.yaml --mode $3 --quiet --summary-json $L/$1.json --log $L/$1.csv \
    > $L/$1.out 2> $L/$1.err &
  T=$!
  arm_firmware $1 config/robot-tcg.yaml
  until_ms=$(( $(now_ms) + 100000 ))
  while ! grep -q '^world done' $L/$1.d.log && kill -0 $T 2>/dev/null && [ $(now_ms) -lt $until_ms ]; do
    sleep 0.2
  done
  kill -TERM $T 2>/dev/null
  tandem_wait $1
  cpu1=$(head -n 1 /proc/stat)
  idle=$(echo "$cpu0 $cpu1" | awk '{ t0 = 0; for (i = 2; i <= 11; i++) t0 += $i;
    t1 = 0; for (i = 13; i <= 22; i++) t1 += $i; printf "%d", 100 * ($16 - $5) / (t1 - t0) }')
  FW=tandem-sim
  stop_drives
  ok=1; why=""
  w=$(grep '^world done' $L/$1.d.log | head -n 1)
  [ -n "$w" ] || no world_not_done
  wv() { echo "$w" | sed -n "s/.* $1=\([-0-9.e+]*\).*/\1/p"; }
  lt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 < b + 0) }'; }
  lt "$(wv goal_error_m)" 0.05 || no goal
  lt "$(wv goal_yaw_error_rad)" 0.05 || no goal_yaw
  lt "$(wv rms_base_velocity_error_mps)" 0.2 || no base_velocity
  lt "$(wv final_base_speed_mps)" 0.01 || no base_not_at_rest
  [ -z "$(faults $L/$1.json)" ] || no faults
  [ "$(jget $L/$1.json watchdog_trips)" = 0 ] || no watchdog
  grep -q 'tandem rc=0' $L/$1.err || no rc
  f=$(jget $L/$1.json rms_interaction_force_n)
  lt 0 "$f" && lt "$f" 40 || no interaction_force
  if [ "$3" = intent ]; then lt 0 "$(jget $L/$1.json intent_ticks)" || no intent_ticks; fi
  lag=$(grep -h '^drive-sim-lag' $L/$1.d.log | sed 's/.*p99_ms=\([0-9]*\) max_ms=\([0-9.]*\).*/\1\/\2/')
  # Frames the firmware's sockets lost (receive queue full), per bus: a loss froze its readings
  # once (the velocity jump after it tripped base_accel_limit).
  rxd=$(sed -n 's/^socketcan \(vcan[0-9]\):.* rx_dropped=\([0-9]*\).*/\1:\2/p' $L/$1.err | tr '\n' ' ' | sed 's/ $//')
  detail="$(summary $1) mode=$3 rms_force_n=$f intent_ticks=$(jget $L/$1.json intent_ticks) $(echo "$w" | sed 's/^world done t=[0-9.]* started=1 //') drive_lag_p99/max_ms=$lag guest_idle=${idle}% rx_dropped=[$rxd] failed=[$why]"
  if [ $ok = 0 ] && [ -n "$(first_fault $L/$1.json)" ]; then  # the telemetry around the first fault
    ft=$(fault_tick "$(first_fault $L/$1.json)")
    awk -F, -v t="$ft" 'NR == 1 || ($1 >= t - 20 && $1 <= t + 2)' $L/$1.csv > $L/$1.around
  fi
  result $1 $ok "$detail" $L/$1.err $L/$1.json $L/$1.d.log $L/$1.around
}
# The drive process at SCHED_FIFO 70, below the firmware's 80 (pinned to CPU 1 by robot.yaml):
# on the robot the drives are separate hardware that never waits behind a shell or candump.
# Measured on lateral_left: drive lag p99 11-14 ms without, 1-2 ms with (the result unchanged).
TASK_DRIVE_ARGS="--fifo 70"
for t in forward lateral_left rotate_ccw; do
  for m in follow intent; do
    want task_${t}_$m && task_run task_${t}_$m $t $m
  done
done
