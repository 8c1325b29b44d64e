#!/usr/bin/env bash
# Usage: cli_test.sh TANDEM_SIM_BINARY CASE [TANDEM_BINARY]   (run from the repository root)
# Every case runs tandem-sim (the firmware with the simulated robot) except `production`, which
# runs the production binary tandem (third argument).
set -uo pipefail
tandem=$1
case_name=$2
production=${3:-}
tmp=$(mktemp -d /tmp/tandem_cli.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

fail() { echo "FAIL [$case_name]: $*" >&2; echo "--- stdout:" >&2; cat "$tmp/out" >&2 2>/dev/null; echo "--- stderr:" >&2; cat "$tmp/err" >&2 2>/dev/null; exit 1; }
run() { "$tandem" "$@" >"$tmp/out" 2>"$tmp/err"; echo $?; }
expect_rc() { [[ $1 == "$2" ]] || fail "exit code $1, expected $2"; }
expect_err() { grep -qF -- "$1" "$tmp/err" || fail "stderr lacks: $1"; }
expect_out() { grep -qF -- "$1" "$tmp/out" || fail "stdout lacks: $1"; }
json_check() {  # json_check FILE PYTHON_EXPR (s = the parsed summary)
  python3 -c "import json,sys; s=json.load(open('$1')); sys.exit(0 if ($2) else 1)" || fail "summary check failed: $2 ($(cat "$1"))"
}

case $case_name in
  help)
    expect_rc "$(run help)" 0; expect_out "tandem run --config FILE" ;;
  no_args)
    expect_rc "$(run)" 2; expect_err "missing command: expected run, check-config, ctl or help" ;;
  missing_config)
    expect_rc "$(run run --duration 1)" 2; expect_err "run: missing --config FILE" ;;
  bad_duration)
    expect_rc "$(run run --config config/sim.yaml --duration abc)" 2
    expect_err "option --duration: expected seconds in [0, 86400] (0 = until SIGINT/SIGTERM) or plan (the task's whole plan), got 'abc'" ;;
  bad_mode)
    expect_rc "$(run run --config config/sim.yaml --mode lead)" 2
    expect_err "option --mode: expected follow, intent or preview, got 'lead'" ;;
  bad_seed)
    expect_rc "$(run run --config config/sim.yaml --seed -4)" 2
    expect_err "option --seed: expected an unsigned integer, got '-4'" ;;
  unknown_option)
    expect_rc "$(run run --config config/sim.yaml --speed 3)" 2
    expect_err "unknown option '--speed': expected one of --config" ;;
  bad_task)
    expect_rc "$(run run --config config/sim.yaml --task dance)" 2
    expect_err "config/sim.yaml: 'sim.task': expected one of" ;;
  check_ok)
    expect_rc "$(run check-config config/sim.yaml)" 0; expect_out "config/sim.yaml: ok"
    expect_out "bus (simulated): 4 wheel drives, 3100 frames/s, 30.3 % of 1000 kbit/s worst case (limit 70 %)"
    expect_rc "$(run check-config config/robot.yaml)" 0
    expect_out "bus can0: 4 wheel drives, 3100 frames/s, 30.3 % of 1000 kbit/s worst case (limit 70 %)"
    # The robot's arms are on CAN: one bus per arm, each with its own load.
    expect_out "bus can1: 7 joint drives (left arm, cyclic synchronous torque), 5200 frames/s, 51.8 % of 1000 kbit/s worst case (limit 70 %)"
    expect_out "bus can2: 7 joint drives (right arm, cyclic synchronous torque), 5200 frames/s" ;;
  production)
    # The production firmware has the real backend only: a simulation config is refused at
    # load, naming the binary that has the simulation; the robot's config is fine.
    [[ -x $production ]] || fail "the production case needs the tandem binary as third argument"
    tandem=$production
    expect_rc "$(run check-config config/robot.yaml)" 0; expect_out "config/robot.yaml: ok (backend socketcan"
    expect_rc "$(run check-config config/sim.yaml)" 2
    expect_err "config/sim.yaml: 'backend': sim is not in this binary"
    expect_err "the simulated robot runs in tandem-sim"
    expect_rc "$(run run --config config/sim.yaml --duration 1)" 2
    expect_err "config/sim.yaml: 'backend': sim is not in this binary"
    expect_rc "$(run help)" 0; expect_out "tandem-sim takes the same" ;;
  check_bad)
    sed -e 's/^  period_us: 5000.*/  period_us: fast/' -e 's/^  mode: follow.*/  mode: lead/' \
      config/sim.yaml >"$tmp/bad.yaml"
    echo "extra_section: 1" >>"$tmp/bad.yaml"
    expect_rc "$(run check-config "$tmp/bad.yaml")" 2
    line=$(grep -n '^  period_us: 5000' config/sim.yaml | cut -d: -f1)
    expect_err "$tmp/bad.yaml:$line: 'loop.period_us': expected an integer in [500, 100000], got \"fast\""
    expect_err "'control.mode': expected one of follow, intent, preview, got \"lead\""
    expect_err "unknown key 'extra_section'"
    expect_err "3 error(s)" ;;
  leader_trial)
    # A synthetic recorded trial (a 0.6 m minimum-jerk move at 120 Hz, time origin 3 s) as the
    # leader's path: the run covers the whole trial, ends without a fault and names the trial.
    python3 -c "
print('t_s,x_m,y_m,z_m')
for i in range(601):
    t = i / 120.0; u = min(max((t - 1.0) / 3.0, 0.0), 1.0)
    print('%.5f,%.6f,%.6f,%.6f' % (3.0 + t, 0.2 + 0.6 * (10*u**3 - 15*u**4 + 6*u**5), 0.1, 0.8))
" >"$tmp/trial.csv"
    expect_rc "$(run run --config config/sim.yaml --leader-trial "$tmp/trial.csv" --duration plan \
      --mode follow --quiet --summary-json "$tmp/s.json")" 0
    expect_out "== tandem run: backend sim, task recorded, mode follow"
    expect_out "leader: recorded trial $tmp/trial.csv"
    expect_err "ticks planned, lockstep, leader trial $tmp/trial.csv"
    # 0.5 s hold + 5 s trial + 2 s of ramps + 1 s settle = 1700 ticks, then the stop.
    json_check "$tmp/s.json" "s['leader_trial'] == '$tmp/trial.csv' and s['task'] == 'recorded'"
    json_check "$tmp/s.json" "s['ticks'] >= 1700 and s['safety_state'] == 'safe_stop' and s['faults'] == []"
    json_check "$tmp/s.json" "s['goal_error_m'] < 0.05" ;;
  leader_trial_bad)
    printf 't_s,x_m,y_m,z_m\n0,0,0,0\n0.01,0,zero,0\n' >"$tmp/bad.csv"
    expect_rc "$(run run --config config/sim.yaml --leader-trial "$tmp/bad.csv" --quiet)" 1
    expect_err "config/sim.yaml: 'sim.leader_trial': $tmp/bad.csv:3: column y_m = 'zero', expected a finite number"
    expect_rc "$(run run --config config/sim.yaml --leader-trial "$tmp/none.csv" --quiet)" 1
    expect_err "$tmp/none.csv:0: cannot open file" ;;
  run_summary)
    # Duration 0: the whole forward plan, so the stop happens with the table at rest.
    expect_rc "$(run run --config config/sim.yaml --duration plan --seed 5 --mode intent --quiet \
      --log "$tmp/log.csv" --summary-json "$tmp/s.json")" 0
    expect_out "== tandem run: backend sim, task forward, mode intent, seed 5"
    for k in ticks overruns watchdog_trips tick_compute_us wakeup_latency_us safety_state faults \
             rms_interaction_force_n rms_base_velocity_error_mps prediction_mse_mps2 log_rows_dropped; do
      json_check "$tmp/s.json" "'$k' in s"
    done
    json_check "$tmp/s.json" "s['ticks'] >= 3000 and s['safety_state'] == 'safe_stop' and s['faults'] == []"
    json_check "$tmp/s.json" "s['goal_error_m'] < 0.05 and s['intent_ticks'] > 0" 
    json_check "$tmp/s.json" "all(k in s['tick_compute_us'] for k in ('median','p99','max'))"
    json_check "$tmp/s.json" "s['tick_compute_us']['max'] > 0 and s['log_rows_dropped'] == 0"
    rows=$(( $(wc -l <"$tmp/log.csv") - 1 ))
    json_check "$tmp/s.json" "s['log_rows'] == $rows" ;;
  sigint|sigterm)
    sig=INT; [[ $case_name == sigterm ]] && sig=TERM
    # Lockstep with duration 0, which runs until the signal on every backend: the run must end
    # with a completed, fault-free stop. The signal is sent once the log shows the run past
    # the task's plan (lateral_left: ~4,300 ticks), with the simulated leader at rest: a stop
    # while the leader walks on ends, by design, in a gripper displacement fault, and where the
    # signal lands would then depend on the machine's speed (ASan: ~1,400 ticks/s).
    "$tandem" run --config config/sim.yaml --task lateral_left --duration 0 --quiet \
      --log "$tmp/log.csv" --summary-json "$tmp/s.json" >"$tmp/out" 2>"$tmp/err" &
    pid=$!
    for _ in $(seq 1200); do
      (( $(wc -l <"$tmp/log.csv" 2>/dev/null || echo 0) > 5000 )) && break
      sleep 0.1
    done
    kill -s "$sig" "$pid"
    wait "$pid"; rc=$?
    expect_rc "$rc" 0
    json_check "$tmp/s.json" "s['stopped_by_signal'] and s['safety_state'] == 'safe_stop'"
    json_check "$tmp/s.json" "s['ticks'] < 600 * 200"
    rows=$(( $(wc -l <"$tmp/log.csv") - 1 ))
    json_check "$tmp/s.json" "s['log_rows'] == $rows and $rows == s['ticks']"
    # The last logged row shows the completed stop: state safe_stop (3), wheels commanded 0.
    # Columns by name: the log gains columns (guard_weight, guard_fallback) now and then.
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next } { last = $0 }
             END { split(last, f, ","); exit !(f[col["safety_state"]] == 3 && f[col["wheel_fl_radps"]] == 0 &&
                                               f[col["wheel_fr_radps"]] == 0) }' "$tmp/log.csv" \
      || fail "last row is not a completed stop: $(tail -1 "$tmp/log.csv")" ;;
  realtime)
    # Real time on a shared machine: latencies are whatever the machine gives. The run must
    # pace itself (wall time >= simulated time), measure latency and end in a stop; a late tick
    # may legitimately end it in a timing fault (exit 1), but never in any other fault.
    start=$(python3 -c 'import time; print(time.monotonic())')
    # lateral_left: the simulated leader does not react to the robot's end-of-run stop, and on
    # the default task (forward) it starts walking at ~2 s, so a 2 s cut there ends in a
    # gripper_displacement_limit fault by design (the base stopped, the human walked on).
    rc=$(run run --config config/sim.yaml --task lateral_left --duration 2 --realtime --quiet \
           --summary-json "$tmp/s.json")
    wall=$(python3 -c "import time; print(time.monotonic() - $start)")
    [[ $rc == 0 || $rc == 1 ]] || fail "exit code $rc"
    json_check "$tmp/s.json" "s['wakeup_latency_us']['max'] > 0 and (s['ticks'] >= 400 or s['safety_state'] == 'fault')"
    json_check "$tmp/s.json" "$wall >= s['ticks'] * 0.005 * 0.95"
    # Faults are listed in the order they latched: the first must be a timing one; what follows
    # (e.g. the human walking on while the base ramps down) is a consequence of that stop.
    json_check "$tmp/s.json" "len(s['faults']) == 0 or s['faults'][0].split('[')[0].split(' ')[0] in ('loop_overrun','joint_data_stale','base_data_stale','drive_tpdo_stale','drive_heartbeat_lost','base_read_failed','watchdog_trip')"
    [[ $rc == 0 ]] || echo "note: real-time run ended in a timing fault on this machine" ;;
  ctl)
    # The operator's side end to end: a real-time simulated run on the control socket, armed,
    # refused, disarmed, e-stopped and reset with `tandem ctl`, then SIGTERM.
    sock="$tmp/ctl.sock"
    expect_rc "$(run ctl --socket "$sock" status)" 3; expect_err "is the firmware running?"
    expect_rc "$(run ctl --socket "$sock" fly)" 2; expect_err "ctl: unknown argument 'fly'"
    python3 - "$tmp" <<'PY'
import sys
tmp = sys.argv[1]
with open(tmp + "/still.csv", "w") as f:  # a person holding the table still for 60 s
    f.write("t_s,x_m,y_m,z_m\n")
    for i in range(6001):
        f.write("%.2f,0.4,-0.3,0.75\n" % (i * 0.01))
cfg = open("config/sim.yaml").read()
cfg = cfg.replace("input: scripted", "input: socket")
cfg = cfg.replace("socket_path: /tmp/tandem-sim.sock", "socket_path: " + tmp + "/ctl.sock")
# This case is about the operator's protocol, not timing: a loaded machine's late ticks must not
# latch faults of their own (real-time timing is the realtime case's and tests/timing's).
import re
for key, value in (("missed_periods", "400"), ("max_joint_age_ms", "1000"), ("max_base_age_ms", "1000"),
                   ("max_tpdo_age_ms", "1000"), ("max_consecutive_overruns", "0")):
    cfg, n = re.subn(r"(?m)^( +%s: +)\S+" % key, r"\g<1>" + value, cfg)
    assert n == 1, key
open(tmp + "/sim-socket.yaml", "w").write(cfg)
PY
    "$tandem" run --config "$tmp/sim-socket.yaml" --leader-trial "$tmp/still.csv" --duration 60 \
      --realtime --quiet --summary-json "$tmp/s.json" >"$tmp/run.out" 2>"$tmp/run.err" &
    pid=$!
    ctl_until() {  # RC STATE-SUBSTRING COMMAND: retry (10 s) until rc and the reply match
      for _ in $(seq 100); do
        rc=$(run ctl --socket "$sock" "$3")
        [[ $rc == "$1" ]] && grep -qF -- "$2" "$tmp/out" && return 0
        kill -0 $pid 2>/dev/null || fail "the run ended early: $(cat "$tmp/run.err")"
        sleep 0.1
      done
      fail "ctl $3: no reply with rc $1 and '$2'"
    }
    ctl_until 0 "state=ready" status
    ctl_until 0 "ok armed: state=armed" arm
    expect_rc "$(run ctl --socket "$sock" arm)" 1; expect_out "refused already armed"
    expect_rc "$(run ctl --socket "$sock" disarm)" 0; expect_out "ok stopping"
    ctl_until 0 "state=ready" status
    expect_rc "$(run ctl --socket "$sock" estop)" 0; expect_out "ok e-stop"
    ctl_until 0 "state=fault safety=fault faults=" status; expect_out "first_fault=operator_estop"
    expect_rc "$(run ctl --socket "$sock" arm)" 1; expect_out "refused fault latched: reset first"
    expect_rc "$(run ctl --socket "$sock" reset)" 0; expect_out "ok faults cleared, disarmed"
    ctl_until 0 "state=ready" status
    kill -TERM $pid; wait $pid; rc=$?
    [[ $rc == 0 ]] || fail "run exit code $rc: $(cat "$tmp/run.err")"
    json_check "$tmp/s.json" "{k: v for k, v in s['operator'].items() if k != 'refused'} == {'input': 'socket', 'arms': 1, 'disarms': 1, 'resets': 1, 'estops': 1} and s['operator']['refused'] >= 2 and s['faults'] == [] and s['faults_cleared'][0].startswith('operator_estop @') and s['stopped_by_signal']"
    [[ ! -e $sock ]] || fail "socket file left behind" ;;
  sd_notify)
    # Under systemd (Type=notify, WatchdogSec): READY=1 once the loop runs, WATCHDOG=1 while it
    # ticks, STOPPING=1 at the end; here a datagram socket stands in for systemd.
    python3 - "$tandem" "$tmp" <<'PY' || fail "sd_notify protocol"
import os, socket, subprocess, sys, time
tandem, tmp = sys.argv[1], sys.argv[2]
path = os.path.join(tmp, "notify.sock")
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(path)
s.settimeout(0.2)
env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="200000")
p = subprocess.Popen([tandem, "run", "--config", "config/sim.yaml", "--task", "lateral_left",
                      "--duration", "2", "--realtime", "--quiet"], env=env,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
msgs = []
deadline = time.monotonic() + 60
while time.monotonic() < deadline:
    try:
        msgs.append(s.recv(4096).decode())
    except socket.timeout:
        if p.poll() is not None:
            break
rc = p.wait()
print("messages:", [m.split("\n")[0] for m in msgs])
ok = (rc in (0, 1) and msgs and msgs[0].startswith("READY=1") and msgs[-1] == "STOPPING=1"
      and sum(m == "WATCHDOG=1" for m in msgs) >= 3)
sys.exit(0 if ok else 1)
PY
    # Not under systemd: nothing is sent and nothing fails.
    expect_rc "$(run run --config config/sim.yaml --duration 1 --quiet)" 0 ;;
  watchdog_device)
    # A watchdog device that is not one: start-up refuses, naming the config field, the device
    # and what failed, before any drive is touched.
    sed -e 's|^  shutdown_timeout_ms: .*|&\n  device: /dev/null|' config/sim.yaml > "$tmp/wd.yaml"
    grep -q '^  device: /dev/null' "$tmp/wd.yaml" || fail "could not add watchdog.device"
    expect_rc "$(run run --config "$tmp/wd.yaml" --duration 1 --quiet)" 1
    expect_err "start-up failed: $tmp/wd.yaml: 'watchdog.device': /dev/null: setting the timeout to 5 s failed"
    # Without the in-process watchdog there is nothing to withhold the feed: refused.
    sed -e 's|^  enabled: true|  enabled: false|' "$tmp/wd.yaml" > "$tmp/wd-off.yaml"
    expect_rc "$(run check-config "$tmp/wd-off.yaml")" 2
    expect_err "'watchdog.device': expected \"\" when watchdog.enabled is false" ;;
  *) fail "unknown case" ;;
esac
echo "ok [$case_name]"
