# tandem on a SocketCAN wheel bus: the four drives on vcan0 (tandem-drive-sim, or real drives on
# can0 after changing can.interface), arms simulated (holding their grasp pose, nothing attached),
# wall clock. Used by the hardware-in-loop harness (tests/hil) and bench tests.
#   tandem-drive-sim --can vcan0 --nodes 1,2,3,4 &   tandem run --config config/vcan.yaml --realtime
# Every key is checked at start-up; unknown keys are errors. `tandem check-config config/vcan.yaml`.
backend: socketcan

can:
  interface: vcan0
  node_ids: [1, 2, 3, 4]       # front-left, front-right, rear-left, rear-right
  master_heartbeat_ms: 10
  master_loss_reaction:
    missed_heartbeats: 10      # 0x1016:01 = 100 ms
    abort_connection: fault    # 0x6007
    comm_error: no_change      # 0x1029:01

loop:
  period_us: 5000            # 200 Hz; the estimator's window assumes exactly this
  realtime: best_effort      # off | best_effort | required (used with `tandem run --realtime`)
  sched_fifo_priority: 0     # 1..99 = SCHED_FIFO at that priority (needs realtime != off)
  lock_memory: false         # mlockall before the loop
  cpu: -1                    # pin the loop thread to this CPU; -1 = no pinning
  prefault_stack_kib: 256

watchdog:
  enabled: true
  missed_periods: 3          # real-time runs: trip after 3 missed periods (15 ms)
  lockstep_timeout_ms: 2000  # lockstep runs: wall time without a tick before tripping
  startup_timeout_ms: 30000  # CAN boot-up + SDO configuration, retries included
  shutdown_timeout_ms: 5000  # drives disabled + NMT stop at the end
  stop_retry_us: 1000        # after a trip: between rounds of stop frames (until 3 go out whole)

telemetry:
  log: ""                    # CSV path; "" = no log (tandem run --log FILE overrides)
  ring_rows: 16384
  on_full: drop              # real time: a full ring drops rows (counted), never blocks the loop
  status_period_s: 1.0

sim:
  seed: 1
  task: forward              # see hal/sim/dyad_motion.hpp (forward, lateral_left, hallway_left, ...)
  duration_s: 20             # run length; tandem run --duration S overrides
  substep_us: 1000

model:
  path: ""                   # "" = built-in reference model until config/models/default.tdm ships
  predictor: float           # float | fixed | constant_velocity | poly8
  guard:                     # run-time guard: the prediction is never much worse than constant velocity
    enabled: true            # (estimator/guarded_predictor.hpp; not applied to constant_velocity)
    time_constant_s: 2.0     # memory of the online scores that set the per-step blend weights
    margin: 0.03             # fall back to constant velocity once the blend's squared error exceeds
    alarm_budget_s: 0.2      # (1 + margin) x constant velocity's by this many seconds of its error
    min_gain: 0.0            # blend only while its recent record (each moment alike) beats constant velocity
    min_evidence_s: 1.0      # constant velocity until this much has been scored since a reset
    risk_allowance: 0.0005   # risk budget: the output never costs more than this fraction over constant velocity
    risk_sigmas: 2.0         # (its worst case: constant velocity errs by this x its recent RMS, against the network)

robot:
  wheel_radius_m: 0.0762
  half_length_m: 0.25
  half_width_m: 0.28
  gripper_offset_m: 0.025

control:
  mode: follow               # follow | intent
  stiffness_nm_per_rad: [30, 30, 20, 20, 8, 8, 4]    # joint impedance of the hold
  damping_nms_per_rad: [3, 3, 2, 2, 0.8, 0.8, 0.4]
  gain_xy_per_s: 6.0          # base velocity per metre of gripper displacement (1/s)
  gain_yaw_per_s: 6.0
  deadband_m: 0.002
  deadband_rad: 0.005
  max_speed_mps: 1.3          # a brisk leader walks at up to 1.2 m/s
  max_yaw_rate_radps: 0.8
  max_accel_mps2: 1.5
  max_yaw_accel_radps2: 2.0
  ff_gain: 1.0               # intent mode: predicted velocity feed-forward
  ff_horizon_steps: 10
  ff_window_steps: 5
  ff_max_speed_mps: 1.5
  ff_max_disagreement_mps: 0.5

safety:
  joint_position_margin_rad: 0.02
  max_effort_nm: [25, 25, 25, 25, 8, 8, 8]
  max_gripper_displacement_m: 0.25   # lift tasks move the table 0.1-0.2 m vertically
  max_base_speed_mps: 1.5
  max_base_yaw_rate_radps: 1.5
  max_base_accel_mps2: 3.0
  accel_window_ticks: 10
  max_wheel_speed_radps: 15.0
  max_joint_age_ms: 20
  max_base_age_ms: 20
  max_tpdo_age_ms: 20
  drive_enable_grace_ticks: 100
  max_table_speed_mps: 2.5
  max_table_accel_mps2: 30.0
  max_prediction_invalid_ticks: 20   # sustained NaN predictions: fault (short bursts: fallback)
  max_consecutive_overruns: 3       # a single late tick is counted, three in a row are a fault
  safe_stop_ramp_s: 0.5
  hold_stiffness_nm_per_rad: [30, 30, 20, 20, 8, 8, 4]
  hold_damping_nms_per_rad: [3, 3, 2, 2, 0.8, 0.8, 0.4]
