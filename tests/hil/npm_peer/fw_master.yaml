# tandem's firmware against the JavaScript drives of tests/hil/npm_peer/js_drives.js (the
# `canopen` npm package) on vcan0 inside QEMU (tests/hil/npm_peer/run_npm_peer.sh). Keys not
# given take the loader's defaults (app/config.hpp), which are config/vcan.yaml's values for
# everything set there. Only timing is widened, as tests/hil/run_hil.sh does for TCG: the
# JavaScript peer handled 12-150 of the loop's 200 SYNCs/s in the guest depending on the
# host's load, so its TPDOs and heartbeats arrive late and in bursts, and the loop itself
# stalls up to ~150 ms.
backend: socketcan

operator:
  input: socket
  socket_path: /tmp/tandem-npm-peer.sock
  socket_group: ""

can:
  interface: vcan0
  node_ids: [1, 2, 3, 4]
  master_heartbeat_ms: 10
  bitrate_kbps: 1000
  sdo_timeout_ms: 500          # the JavaScript peer answers SDOs in 10-100 ms under TCG
  master_loss_reaction:
    missed_heartbeats: 200     # 0x1016:01 = 2000 ms (also the firmware's drive heartbeat timeout)
    abort_connection: fault
    comm_error: no_change

loop:
  period_us: 5000

watchdog:
  enabled: true
  missed_periods: 400
  startup_timeout_ms: 60000   # NMT reset, SDO configuration of four JavaScript drives, NMT start
  shutdown_timeout_ms: 5000
  stop_retry_us: 5000

model:
  path: ""
  predictor: constant_velocity  # the MLP rollout is longer than the period under TCG

safety:
  max_joint_age_ms: 1000
  max_base_age_ms: 1000
  max_tpdo_age_ms: 1000
  max_consecutive_overruns: 400
  # Three transitions (shutdown, switch on, enable operation) take a TCG-slowed peer up to
  # seconds; 2000 ticks = 10 s before a drive not enabled is a fault.
  drive_enable_grace_ticks: 2000
  # No table between the simulated arms here (each is pushed on its own): no grip span check
  # (with it, one clean-clone CI run latched grip_span_inconsistent at tick 70, before arming).
  max_grip_span_change_m: 0

# The stand-in for the human on the table (as the HIL's nominal scenario): 2.5 N forward and
# 2.5 N down on each gripper from 2 s to 9 s after start-up, so follow mode commands ~2 rad/s
# per wheel: the target velocities the JavaScript drives must receive.
hil_push:
  force_n: [2.5, 0.0, -2.5]
  start_s: 2.0
  stop_s: 9.0
  ramp_s: 0.5
