# tandem: closed-loop simulation (lockstep: runs as fast as the CPU allows, bit-identical per seed).
# Runs in tandem-sim (the firmware linked with the simulation; the production `tandem` refuses it).
# Every key is checked at start-up; unknown keys are errors. `tandem-sim check-config config/sim.yaml`.
backend: sim

# Who arms the robot: nothing enables the drives before an accepted arm command. `scripted` is
# the simulated operator (simulation only): presses arm once the robot is ready, from arm_at_s
# on, and disarm at disarm_at_s (0 = never). `socket`: `tandem ctl arm|disarm|reset|estop|status`
# (then a fault no longer ends the run: reset and re-arm, or SIGTERM).
operator:
  input: scripted
  arm_at_s: 0.0
  disarm_at_s: 0.0
  socket_path: /tmp/tandem-sim.sock  # input: socket (with --realtime, to arm by hand)
  socket_group: ""

loop:
  period_us: 5000            # 200 Hz; the estimator's window assumes exactly this
  realtime: off              # off | best_effort | required (used with `tandem run --realtime`)
  sched_fifo_priority: 0     # 1..99 = SCHED_FIFO at that priority (needs realtime != off)
  lock_memory: false         # mlockall before the loop
  cpu: -1                    # pin the loop thread to this CPU; -1 = no pinning
  prefault_stack_kib: 256
  max_bridged_gap_ms: 50     # late ticks up to this are interpolated; longer: filter + window restart
  warm_up_us: 0              # real time: read the model into the cache this long before each deadline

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
  on_full: wait              # lockstep only: keep logs complete (hashable); real time: drop
  status_period_s: 1.0

sim:
  seed: 1
  task: forward              # see hal/sim/dyad_motion.hpp (forward, lateral_left, hallway_left, ...)
  duration_s: plan           # the whole task plan plus 1 s (0 = until SIGTERM); --duration S|plan overrides
  substep_us: 1000
  leader_trial: ""           # trial CSV (tools/data/FORMAT.md) the leader follows instead of the task;
                             # "" = the task's plan; tandem run --leader-trial FILE overrides

model:
  path: config/models/default.tdm  # relative to the working directory; "" = built-in reference model
  predictor: float           # float | fixed | constant_velocity | poly8
  guard:                     # run-time guard: the prediction is never much worse than constant velocity
    enabled: true            # (estimator/guarded_predictor.hpp; not applied to constant_velocity)
    time_constant_s: 2.0     # memory of the online scores that set the per-step blend weights
    margin: 0.03             # fall back to constant velocity once the blend's squared error exceeds
    alarm_budget_s: 0.2      # (1 + margin) x constant velocity's by this many seconds of its error
    min_gain: 0.0            # blend only while its recent record (each moment alike) beats constant velocity
    min_evidence_s: 1.0      # constant velocity in a speed regime until this much of it has been scored
    risk_allowance: 0.0005   # risk budget: the output never costs more than this fraction over constant velocity
    risk_sigmas: 2.0         # (its worst case: constant velocity errs by this x its recent RMS, against the network)

robot:
  wheel_radius_m: 0.0762
  half_length_m: 0.25
  half_width_m: 0.28
  gripper_offset_m: 0.025

control:
  mode: follow               # follow | intent | preview
  stiffness_nm_per_rad: [30, 30, 20, 20, 8, 8, 4]    # joint impedance of the hold
  damping_nms_per_rad: [3, 3, 2, 2, 0.8, 0.8, 0.4]
  gain_xy_per_s: 6.0          # base velocity per metre of gripper displacement (1/s)
  gain_yaw_per_s: 6.0
  deadband_m: 0.002
  deadband_rad: 0.005
  max_speed_mps: 1.3          # a brisk leader walks at up to 1.2 m/s
  max_yaw_rate_radps: 0.8
  max_wheel_speed_radps: 30.0  # = (sqrt(2) * 1.3 + 0.53 * 0.8) / 0.0762: the envelope of the two above
  max_accel_mps2: 2.5          # > the leader's 0.8-1.5 m/s^2 walking ramps (dyad motion before c838d37),
                               # so the base can close the gap it builds up (1.5 left a lateral walk
                               # with the table lifted 0.17 m rate-limited at 0.73 of 1.06 m/s wanted);
                               # the safety monitor's limit is 3.0, and with the rougher c838d37
                               # motion some runs now reach it (base_accel_limit): retune with it
  max_yaw_accel_radps2: 2.0
  ff_gain: 0.5               # intent mode: predicted velocity feed-forward. The prediction tracks
                             # the measured table velocity (within ~0.03 m/s), which is mostly the
                             # robot's own motion: at 1.0 the command is ~v + gain * displacement,
                             # an integrator with no damping of its own (open_long seed 5: the
                             # feed-forward drifted 0.45 m/s sideways with a yaw swing and faulted);
                             # at k it acts like follow with gain_xy / (1 - k) = 12/s
  ff_horizon_steps: 10
  ff_window_steps: 5
  preview_smoothing: 100     # preview mode: cost of a velocity change per step in the plan over
                             # the 50 predicted steps (control/preview.hpp): brakes ~10 steps early
  ff_max_speed_mps: 1.5
  ff_max_disagreement_mps: 0.5
  tank:                      # energy tank on the person-robot port (control/energy_tank.hpp): the
    enabled: true            # intent term may only deliver energy the tank holds, refilled by a share
    initial_j: 1.0           # of what the robot absorbs from the person; so whatever the prediction,
    max_j: 2.0               # the intent term cannot make the coupled system active
    harvest_fraction: 0.5
  lift:                      # intent and preview modes: the arms lift and lower with the person
    enabled: true            # (control/arm_lift.hpp); follow mode holds the start pose
    gain: 0.0                # of the predicted vz: 0.5 and 1 measured no better (docs/partner.md)
    carried_force_n: 9.7     # the share of the 98 N table the follower's arms carry at rest here,
                             # so intent carries the same load; on a robot: its share of the table
    force_time_s: 0.1        # return to the carried force
    deflection_band_m: 0.05  # the hold within this of the carrying deflection (0.01-0.03: more faults)
    max_lift_m: 0.3          # the motion model lifts 0.15-0.3 m

safety:
  joint_position_margin_rad: 0.02
  max_effort_nm: [25, 25, 25, 25, 8, 8, 8]
  max_gripper_displacement_m: 0.25   # lift tasks move the table 0.1-0.2 m vertically
  max_grip_span_change_m: 0.01       # distance between the grippers (rigid table): a frozen or slipped
                                     # encoder; the simulated grasps give <= 0.4 mm, measure a real one
  max_base_speed_mps: 1.5
  max_base_yaw_rate_radps: 1.5
  max_base_accel_mps2: 3.0
  accel_window_ticks: 10
  max_wheel_speed_radps: 30.0       # clamp >= control's: 15 rad/s (1.14 m/s) is below a brisk walk
  max_wheel_accel_radps2: 60.0      # set-point rate limit (the controller's own: ~42)
  max_joint_age_ms: 20
  max_base_age_ms: 20
  max_tpdo_age_ms: 20
  drive_enable_grace_ticks: 100
  max_table_speed_mps: 2.5
  max_table_accel_mps2: 30.0
  max_prediction_invalid_ticks: 20   # sustained NaN predictions: fault (short bursts: fallback)
  max_consecutive_overruns: 3       # a single late tick is counted, three in a row are a fault
  max_consecutive_write_failures: 2 # HAL writes failing two ticks in a row: fault (0 = never)
  safe_stop_ramp_s: 0.5
  hold_stiffness_nm_per_rad: [30, 30, 20, 20, 8, 8, 4]
  hold_damping_nms_per_rad: [3, 3, 2, 2, 0.8, 0.8, 0.4]
