# tandem: closed-loop simulation (lockstep: runs as fast as the CPU allows, bit-identical per seed).
# Every key is checked at start-up; unknown keys are errors. `tandem check-config config/sim.yaml`.
backend: sim

loop:
  period_us: 5000            # 200 Hz; the estimator's window assumes exactly this
  realtime: off              # off | best_effort | required (used with `tandem run --realtime`)
  sched_fifo_priority: 0     # 1..99 = SCHED_FIFO at that priority (needs realtime != off)
  lock_memory: false         # mlockall before the loop
  cpu: -1                    # pin the loop thread to this CPU; -1 = no pinning
  prefault_stack_kib: 256
  max_skipped_periods: 2     # an overrun that skips more periods than this is a fault

watchdog:
  enabled: true
  missed_periods: 3          # real-time runs: trip after 3 missed periods (15 ms)
  poll_period_us: 1000
  lockstep_timeout_ms: 2000  # lockstep runs: wall time without a tick before tripping

telemetry:
  log: ""                    # CSV path; "" = no log (tandem run --log FILE overrides)
  ring_rows: 16384
  on_full: wait              # lockstep only: keep logs complete (hashable); real time: drop
  status_period_s: 1.0

sim:
  seed: 1
  task: straight
  duration_s: 20.0
  substep_us: 1000

model:
  path: config/models/default.tdm
  predictor: float           # float | fixed | constant_velocity | poly8

control:
  mode: follow               # follow | intent
  base_gain_per_s: 2.0
  base_max_speed_mps: 0.8
  base_max_accel_mps2: 1.5
  base_max_yaw_rate_radps: 0.8
  joint_stiffness_nm_per_rad: 30.0
  joint_damping_nms_per_rad: 4.0
  feedforward_gain: 1.0
  feedforward_horizon_steps: 20
  max_prediction_disagreement_mps: 0.5

safety:
  max_base_speed_mps: 1.0
  max_base_accel_mps2: 3.0
  max_joint_velocity_radps: 2.0
  max_effort_nm: 50.0
  max_interaction_force_n: 80.0
  max_sensor_age_ms: 20
  safe_stop_ramp_s: 0.5
  max_predicted_speed_mps: 3.0
