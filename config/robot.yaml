# tandem on the robot computer: the service's configuration (installed as /etc/tandem/robot.yaml,
# run by tandem.service; docs/deployment.md). The wheels are four CiA 402 drives on can0 (set the
# bit rate with `ip link`, see the deployment page); the drives are enabled only after
# `tandem ctl arm` on the control socket. Real-time settings are required: the unit grants
# CAP_SYS_NICE and CAP_IPC_LOCK for SCHED_FIFO and mlockall, pins the loop to CPU 1.
# NOT YET A WHOLE ROBOT: the arms are still simulated inside the process, holding their grasp
# pose (arm joints on CAN are issue 12); nothing but the wheels is real. Never run it on a robot
# that may not move. `tandem check-config /etc/tandem/robot.yaml` checks every key.
backend: socketcan

# Arming: the drives are enabled only by `tandem ctl --config /etc/tandem/robot.yaml arm` (also
# disarm, reset, estop, status). The socket file is mode 0660 (socket_group: the group allowed
# to command; "" = the process's own). A fault keeps the process up until reset or SIGTERM.
operator:
  input: socket
  socket_path: /run/tandem/ctl.sock
  socket_group: tandem
  panel_node_id: 0           # the operator's panel on can0 (CiA 401-style: e-stop, enable, arm,
  panel_timeout_ms: 200      # reset, disarm; hal/canopen/input_node.hpp); 0 = none

can:
  interface: can0
  node_ids: [1, 2, 3, 4]       # front-left, front-right, rear-left, rear-right
  master_heartbeat_ms: 10      # the controller's heartbeat period (sent from the loop)
  bitrate_kbps: 1000           # the rate `ip link` set (vcan has none): check-config's bus load
  sdo_timeout_ms: 50           # per SDO answer at start-up (two retries after a timeout)
  master_loss_reaction:        # what each drive does when that heartbeat stops: written to every
                               # drive at start-up and read back (a drive that differs stops it)
    missed_heartbeats: 10      # consumer time 0x1016:01 = 10 x 10 ms = 100 ms, also the
                               # controller's timeout for the drives' heartbeats
    abort_connection: fault    # 0x6007: fault | quick_stop | disable_voltage | none (never on a
                               # robot: the wheels keep their last speed). fault ramps down by the
                               # drive's fault reaction and latches: nothing moves before a reset
    comm_error: no_change      # 0x1029:01: no_change | pre_operational | stopped; no_change keeps
                               # the TPDOs going, so a controller that comes back sees the fault


# The arms: every joint a CiA 402 drive, one bus per arm (7 joints at 200 Hz fill about half of
# a 1 Mbit/s bus: both on one is refused by the 70 % check). Same heartbeats and loss reaction as
# the wheels (can.master_loss_reaction). `tandem check-config` prints every bus's load.
arms:
  source: can                # can | simulated (bench only: simulated arms inside the firmware)
  mode: torque               # torque: CST (mode 10), impedance + gravity compensation computed
                             # here; position: CSP (mode 8), the drive's own position gains
  bitrate_kbps: 1000
  increments_per_rev: 4096   # 0x608F of every joint (encoder increments per motor turn)
  gear_ratio: 100            # 0x6091 (motor turns per joint turn)
  max_torque_per_mille: 1000 # 0x6072 (per mille of the rated torque 0x6076, read at start-up)
  left:
    interface: can1
    node_ids: [11, 12, 13, 14, 15, 16, 17]   # s0 s1 e0 e1 w0 w1 w2
    polarity: [1, 1, 1, 1, 1, 1, 1]          # -1: the drive counts against the URDF's axis
  right:
    interface: can2
    node_ids: [21, 22, 23, 24, 25, 26, 27]
    polarity: [1, 1, 1, 1, 1, 1, 1]

loop:
  period_us: 5000            # 200 Hz; the estimator's window assumes exactly this
  realtime: required      # off | best_effort | required (used with `tandem run --realtime`)
  sched_fifo_priority: 80     # 1..99 = SCHED_FIFO at that priority (needs realtime != off)
  lock_memory: true          # mlockall before the loop
  cpu: 1                     # pin the loop thread to this CPU; -1 = no pinning
  prefault_stack_kib: 256
  flush_denormals: true     # FTZ/DAZ on the loop thread
  max_bridged_gap_ms: 50     # late ticks up to this are interpolated; longer: filter + window restart
  warm_up_us: 300            # read the model into the cache this long before each deadline (docs/timing.md)

watchdog:
  enabled: true
  missed_periods: 3          # real-time runs: trip after 3 missed periods (15 ms)
  lockstep_timeout_ms: 2000  # lockstep runs: wall time without a tick before tripping
  startup_timeout_ms: 30000  # CAN boot-up + SDO configuration, retries included
  shutdown_timeout_ms: 5000  # drives disabled + NMT stop at the end
  device: /dev/watchdog      # the kernel's watchdog: resets the machine 5 s after the feeding stops
  device_timeout_s: 5        # (a hardware driver, or `modprobe softdog`; see docs/deployment.md)
  stop_retry_us: 1000        # after a trip: between rounds of stop frames (until 3 go out whole)

telemetry:
  log: ""                    # CSV path; "" = no log (tandem run --log FILE overrides)
  ring_rows: 16384
  on_full: drop              # real time: a full ring drops rows (counted), never blocks the loop
  status_period_s: 1.0

sim:
  seed: 1
  task: forward              # see hal/sim/dyad_motion.hpp (forward, lateral_left, hallway_left, ...)
  duration_s: 0              # 0: run until SIGTERM (systemctl stop)
  substep_us: 1000

model:
  path: /usr/share/tandem/models/default.tdm  # relative to the working directory; "" = built-in reference model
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
  max_accel_mps2: 2.5          # the control law and limits of config/sim.yaml, which the
                               # closed-loop tests validate (tests/app/test_config.cpp keeps the
                               # three shipped configs equal here); see its comments for why
  max_yaw_accel_radps2: 2.0
  ff_gain: 0.5               # intent mode: predicted velocity feed-forward; 1.0 is an undamped
                             # integrator (config/sim.yaml). At 1.0 the HIL's lateral_left in
                             # intent mode read 0.23 m/s rms base velocity error (0.16 at 0.5)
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
    enabled: false           # (control/arm_lift.hpp). Off until carried_force_n is measured on this
    gain: 0.0                # robot with its table: the telemetry's force_z_n while it holds the
    carried_force_n: 9.7     # table still in follow mode (9.7: config/sim.yaml's simulated table)
    force_time_s: 0.1        # return to the carried force
    deflection_band_m: 0.05  # the hold within this of the carrying deflection (0.01-0.03: more faults)
    max_lift_m: 0.3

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
  max_wheel_speed_radps: 30.0       # clamp >= control's (as config/sim.yaml)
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
