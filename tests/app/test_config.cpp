#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "app/canopen_config.hpp"
#include "app/config.hpp"
#include "config_fixture.hpp"

using tandem::app::kDurationPlan;
using tandem::app::load_config_file;
using tandem::app::load_config_string;

using tandem::app::testing::only_error;

TEST(Config, ShippedSimConfigIsValid) {
  const auto r = load_config_file("config/sim.yaml");
  for (const auto& e : r.errors) ADD_FAILURE() << e;
  EXPECT_EQ(r.config.backend, tandem::app::Backend::sim);
  EXPECT_EQ(r.config.loop.period_ns, 5'000'000);
  EXPECT_EQ(r.config.watchdog.missed_periods, 3);
}

TEST(Config, DefaultsWhenSectionsAbsent) {
  const auto r = load_config_string("backend: sim\n", "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_EQ(r.config.telemetry.ring_rows, 16384);
  EXPECT_EQ(r.config.control.mode, tandem::app::ControlMode::follow);
}

TEST(Config, ValuesAreRead) {
  const auto r = load_config_string(
      "backend: sim\nloop:\n  period_us: 4000\nsim:\n  seed: 77\n  task: rotate_ccw\n"
      "control:\n  mode: intent\n  ff_gain: 0.5\n",
      "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_EQ(r.config.loop.period_ns, 4'000'000);
  EXPECT_EQ(r.config.sim.seed, 77u);
  EXPECT_EQ(r.config.sim.task, "rotate_ccw");
  EXPECT_EQ(r.config.control.mode, tandem::app::ControlMode::intent);
  EXPECT_DOUBLE_EQ(r.config.control.ff_gain, 0.5);
  EXPECT_DOUBLE_EQ(r.config.safety.period_s, 0.004);  // shared from loop.period_us
}

TEST(Config, PreviewModeAndItsSmoothingAreRead) {
  const auto r =
      load_config_string("control:\n  mode: preview\n  preview_smoothing: 25\n", "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_EQ(r.config.control.mode, tandem::app::ControlMode::preview);
  EXPECT_DOUBLE_EQ(r.config.control.preview_smoothing, 25.0);
  const std::string e = only_error("control:\n  preview_smoothing: -1\n");
  EXPECT_NE(e.find("t.yaml:2: 'control.preview_smoothing': expected"), std::string::npos) << e;
}

TEST(Config, UnknownTopLevelKeyNamesKeyLineAndAlternatives) {
  const std::string e = only_error("backend: sim\nlooop:\n  period_us: 5000\n");
  EXPECT_NE(e.find("t.yaml:2: unknown key 'looop'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected one of: backend, loop"), std::string::npos) << e;
}

TEST(Config, UnknownNestedKey) {
  const std::string e = only_error("loop:\n  period_us: 5000\n  perod_us: 3\n");
  EXPECT_NE(e.find("t.yaml:3: unknown key 'loop.perod_us'"), std::string::npos) << e;
}

TEST(Config, IntegerNotANumber) {
  const std::string e = only_error("loop:\n  period_us: fast\n");
  EXPECT_NE(
      e.find("t.yaml:2: 'loop.period_us': expected an integer in [500, 100000], got \"fast\""),
      std::string::npos)
      << e;
}

TEST(Config, IntegerOutOfRange) {
  const std::string e = only_error("loop:\n  sched_fifo_priority: 120\n  realtime: required\n");
  EXPECT_NE(e.find("'loop.sched_fifo_priority': expected an integer in [0, 99], got \"120\""),
            std::string::npos)
      << e;
}

TEST(Config, FractionalWhereIntegerExpected) {
  const std::string e = only_error("watchdog:\n  missed_periods: 2.5\n");
  EXPECT_NE(e.find("'watchdog.missed_periods': expected an integer"), std::string::npos) << e;
}

TEST(Config, NumberOutOfRangeAndNotFinite) {
  EXPECT_NE(only_error("control:\n  ff_gain: 7\n")
                .find("'control.ff_gain': expected a number in [0, 2], got \"7\""),
            std::string::npos);
  EXPECT_NE(
      only_error("safety:\n  max_table_speed_mps: .nan\n").find("'safety.max_table_speed_mps'"),
      std::string::npos);
}

TEST(Config, BadChoiceListsTheChoices) {
  const std::string e = only_error("control:\n  mode: lead\n");
  EXPECT_NE(
      e.find("t.yaml:2: 'control.mode': expected one of follow, intent, preview, got \"lead\""),
      std::string::npos)
      << e;
}

TEST(Config, BadBoolean) {
  const std::string e = only_error("loop:\n  realtime: best_effort\n  lock_memory: yes\n");
  EXPECT_NE(e.find("'loop.lock_memory': expected true or false, got \"yes\""), std::string::npos)
      << e;
}

TEST(Config, SectionMustBeAMapping) {
  const std::string e = only_error("loop: 5000\n");
  EXPECT_NE(e.find("t.yaml:1: 'loop': expected a mapping, got \"5000\""), std::string::npos) << e;
}

TEST(Config, StringWhereListExpected) {
  const std::string e = only_error("can:\n  node_ids: [1, 2, 2, 4]\n");
  EXPECT_NE(e.find("'can.node_ids': expected a list of 4 distinct integers in [1, 127]"),
            std::string::npos)
      << e;
}

TEST(Config, SyntaxErrorHasLineAndColumn) {
  const auto r = load_config_string("loop:\n  period_us: [1, 2\n", "t.yaml");
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("t.yaml:"), std::string::npos);
  EXPECT_NE(r.errors[0].find("YAML syntax error"), std::string::npos) << r.errors[0];
}

TEST(Config, EmptyDocument) {
  const std::string e = only_error("");
  EXPECT_NE(e.find("empty document"), std::string::npos) << e;
}

TEST(Config, MissingFileNamesThePath) {
  const auto r = load_config_file("/nonexistent/x.yaml");
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("/nonexistent/x.yaml: cannot open"), std::string::npos);
}

TEST(Config, AllErrorsAreReportedNotJustTheFirst) {
  const auto r = load_config_string("loop:\n  period_us: x\n  cpu: y\nfoo: 1\n", "t.yaml");
  EXPECT_EQ(r.errors.size(), 3u);
}

TEST(Config, CrossFieldRingNotPowerOfTwo) {
  const std::string e = only_error("telemetry:\n  ring_rows: 1000\n");
  EXPECT_NE(e.find("'telemetry.ring_rows': expected a power of two, got 1000"), std::string::npos)
      << e;
}

TEST(Config, CrossFieldWaitOnlyInSimulation) {
  const std::string e = only_error("backend: socketcan\ntelemetry:\n  on_full: wait\n");
  EXPECT_NE(e.find("'telemetry.on_full': expected drop with backend socketcan"), std::string::npos)
      << e;
}

// A run on real drives never arms itself: the scripted operator is for simulation only, and a
// socketcan file without an operator section gets the control socket.
TEST(Config, CrossFieldScriptedOperatorOnlyInSimulation) {
  const std::string e = only_error("backend: socketcan\noperator:\n  input: scripted\n");
  EXPECT_NE(e.find("'operator.input': expected socket with backend socketcan"), std::string::npos)
      << e;
  const auto r = load_config_string("backend: socketcan\n", "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_EQ(r.config.operator_input.input, tandem::app::OperatorKind::socket);
  const auto sim = load_config_string("backend: sim\n", "t.yaml");
  EXPECT_EQ(sim.config.operator_input.input, tandem::app::OperatorKind::scripted);
  const std::string late = only_error("operator:\n  arm_at_s: 2\n  disarm_at_s: 1\n");
  EXPECT_NE(late.find("'operator.disarm_at_s': expected 0 (never) or later than arm_at_s"),
            std::string::npos)
      << late;
}

TEST(Config, CrossFieldRealtimeSettingsNeedAPolicy) {
  const std::string e = only_error("loop:\n  sched_fifo_priority: 80\n");
  EXPECT_NE(e.find("'loop.realtime': expected best_effort or required"), std::string::npos) << e;
}

TEST(Config, CrossFieldModelNeeds200Hz) {
  const std::string e = only_error("loop:\n  period_us: 4000\nmodel:\n  path: m.tdm\n");
  EXPECT_NE(e.find("'loop.period_us': expected 5000 when a model is loaded"), std::string::npos)
      << e;
}

TEST(Config, CrossFieldSubstepDividesPeriod) {
  const std::string e = only_error("sim:\n  substep_us: 3000\n");
  EXPECT_NE(e.find("'sim.substep_us': expected a divisor of loop.period_us (5000), got 3000"),
            std::string::npos)
      << e;
}

TEST(Config, JointArrayNeedsSevenNumbers) {
  const std::string e = only_error("control:\n  stiffness_nm_per_rad: [1, 2, 3]\n");
  EXPECT_NE(e.find("'control.stiffness_nm_per_rad': expected a list of 7 numbers"),
            std::string::npos)
      << e;
  const std::string e2 = only_error("safety:\n  max_effort_nm: [1, 2, 3, x, 5, 6, 7]\n");
  EXPECT_NE(e2.find("got \"x\""), std::string::npos) << e2;
}

TEST(Config, ModuleValidationIsReportedUnderItsSection) {
  // ff_window_steps may not exceed ff_horizon_steps: a relation only the controller knows.
  const std::string e = only_error("control:\n  ff_horizon_steps: 5\n  ff_window_steps: 8\n");
  EXPECT_NE(e.find("t.yaml: control.ff_window_steps"), std::string::npos) << e;
}

TEST(Config, ControlSpeedAboveSafetyLimit) {
  const std::string e = only_error("control:\n  max_speed_mps: 1.5\n");
  EXPECT_NE(e.find("'control.max_speed_mps': expected at most safety.max_base_speed_mps"),
            std::string::npos)
      << e;
}

TEST(Config, UnknownTaskListsTheTasks) {
  const std::string e = only_error("sim:\n  task: dance\n");
  EXPECT_NE(e.find("'sim.task': expected one of lateral_left, lateral_right, forward"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("got \"dance\""), std::string::npos) << e;
}

TEST(Config, HilPushIsOffByDefaultAndInShippedConfigs) {
  EXPECT_FALSE(load_config_string("backend: socketcan\n", "t.yaml").config.hil_push.enabled());
  for (const char* path : {"config/sim.yaml", "config/vcan.yaml"}) {
    const auto r = load_config_file(path);
    for (const auto& e : r.errors) ADD_FAILURE() << e;
    EXPECT_FALSE(r.config.hil_push.enabled()) << path;
  }
}

TEST(Config, HilPushValuesAreRead) {
  const auto r = load_config_string(
      "backend: socketcan\nhil_push:\n  force_n: [1.5, -0.5, 0]\n  start_s: 2\n  stop_s: 8\n"
      "  ramp_s: 0.5\n",
      "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_TRUE(r.config.hil_push.enabled());
  EXPECT_DOUBLE_EQ(r.config.hil_push.force_n[0], 1.5);
  EXPECT_DOUBLE_EQ(r.config.hil_push.force_n[1], -0.5);
  EXPECT_DOUBLE_EQ(r.config.hil_push.force_n[2], 0.0);
  EXPECT_DOUBLE_EQ(r.config.hil_push.start_s, 2.0);
  EXPECT_DOUBLE_EQ(r.config.hil_push.stop_s, 8.0);
  EXPECT_DOUBLE_EQ(r.config.hil_push.ramp_s, 0.5);
}

TEST(Config, HilPushKeysAreValidated) {
  const std::string sc = "backend: socketcan\nhil_push:\n";
  std::string e = only_error(sc + "  force_n: [1, 2]\n");
  EXPECT_NE(e.find("t.yaml:3: 'hil_push.force_n': expected a list of 3 numbers (x y z) in "
                   "[-50, 50], got a list of 2"),
            std::string::npos)
      << e;
  e = only_error(sc + "  force_n: [1, 60, 0]\n");
  EXPECT_NE(e.find("'hil_push.force_n': expected a list of 3 numbers"), std::string::npos) << e;
  EXPECT_NE(e.find("got \"60\""), std::string::npos) << e;
  e = only_error(sc + "  start_s: -1\n");
  EXPECT_NE(e.find("'hil_push.start_s': expected a number in [0, 86400], got \"-1\""),
            std::string::npos)
      << e;
  e = only_error(sc + "  ramp_s: soon\n");
  EXPECT_NE(e.find("'hil_push.ramp_s': expected a number in [0, 60]"), std::string::npos) << e;
  e = only_error(sc + "  force: [1, 0, 0]\n");
  EXPECT_NE(e.find("t.yaml:3: unknown key 'hil_push.force' (expected one of: force_n, start_s, "
                   "stop_s, ramp_s)"),
            std::string::npos)
      << e;
  e = only_error("backend: socketcan\nhil_push: 3\n");
  EXPECT_NE(e.find("'hil_push': expected a mapping"), std::string::npos) << e;
}

TEST(Config, HilPushCrossFieldChecks) {
  // A push only exists in the socketcan backend; the sim has its own human.
  std::string e = only_error("backend: sim\nhil_push:\n  force_n: [1, 0, 0]\n  stop_s: 5\n");
  EXPECT_NE(e.find("'hil_push.force_n': expected [0, 0, 0] (no push) unless backend is "
                   "socketcan, got a non-zero force with backend sim"),
            std::string::npos)
      << e;
  e = only_error(
      "backend: socketcan\nhil_push:\n  force_n: [1, 0, 0]\n  start_s: 2\n  stop_s: 2.5\n"
      "  ramp_s: 0.5\n");
  EXPECT_NE(e.find("'hil_push.stop_s': expected at least start_s + 2 * ramp_s (3.000000), got "
                   "2.500000"),
            std::string::npos)
      << e;
  // A zero force is no push: the times are not judged then.
  EXPECT_TRUE(
      load_config_string("backend: sim\nhil_push:\n  force_n: [0, 0, 0]\n  start_s: 9\n", "t.yaml")
          .ok());
}

TEST(Config, GuardIsOnByDefaultAndInEveryShippedConfig) {
  EXPECT_TRUE(load_config_string("backend: sim\n", "t.yaml").config.model.guard.enabled);
  for (const char* path :
       {"config/sim.yaml", "config/vcan.yaml", "tests/fuzz/seeds/config/sim.yaml",
        "tests/fuzz/seeds/config/vcan.yaml"}) {
    const auto r = load_config_file(path);
    for (const auto& e : r.errors) ADD_FAILURE() << e;
    EXPECT_TRUE(r.config.model.guard.enabled) << path;
    EXPECT_EQ(tandem::est::validate(r.config.model.guard), "") << path;
  }
}

TEST(Config, GuardValuesAreRead) {
  const auto r = load_config_string(
      "model:\n  guard:\n    enabled: false\n    time_constant_s: 3.5\n    margin: 0.05\n"
      "    alarm_budget_s: 0.1\n    min_gain: 0.2\n    min_evidence_s: 0.5\n    risk_allowance: "
      "0.01\n"
      "    risk_sigmas: 3\n",
      "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  const tandem::est::GuardConfig& g = r.config.model.guard;
  EXPECT_FALSE(g.enabled);
  EXPECT_DOUBLE_EQ(g.time_constant_s, 3.5);
  EXPECT_DOUBLE_EQ(g.margin, 0.05);
  EXPECT_DOUBLE_EQ(g.alarm_budget_s, 0.1);
  EXPECT_DOUBLE_EQ(g.min_gain, 0.2);
  EXPECT_DOUBLE_EQ(g.min_evidence_s, 0.5);
  EXPECT_DOUBLE_EQ(g.risk_allowance, 0.01);
  EXPECT_DOUBLE_EQ(g.risk_sigmas, 3.0);
}

TEST(Config, GuardKeysAreValidated) {
  const std::string m = "model:\n  guard:\n";
  std::string e = only_error(m + "    enabled: yes please\n");
  EXPECT_NE(e.find("t.yaml:3: 'model.guard.enabled': expected true or false"), std::string::npos)
      << e;
  e = only_error(m + "    time_constant_s: 0\n");
  EXPECT_NE(
      e.find(
          "t.yaml:3: 'model.guard.time_constant_s': expected a number in [0.05, 600], got \"0\""),
      std::string::npos)
      << e;
  e = only_error(m + "    margin: 1.5\n");
  EXPECT_NE(e.find("'model.guard.margin': expected a number in [0, 1], got \"1.5\""),
            std::string::npos)
      << e;
  e = only_error(m + "    alarm_budget_s: .nan\n");
  EXPECT_NE(e.find("'model.guard.alarm_budget_s': expected a number in [0, 10]"), std::string::npos)
      << e;
  e = only_error(m + "    min_evidence_s: -1\n");
  EXPECT_NE(e.find("'model.guard.min_evidence_s': expected a number in [0, 600], got \"-1\""),
            std::string::npos)
      << e;
  e = only_error(m + "    min_gain: 2\n");
  EXPECT_NE(e.find("'model.guard.min_gain': expected a number in [0, 1], got \"2\""),
            std::string::npos)
      << e;
  e = only_error(m + "    risk_allowance: 1.5\n");
  EXPECT_NE(e.find("'model.guard.risk_allowance': expected a number in [0, 1], got \"1.5\""),
            std::string::npos)
      << e;
  e = only_error(m + "    risk_sigmas: -2\n");
  EXPECT_NE(e.find("'model.guard.risk_sigmas': expected a number in [0, 100], got \"-2\""),
            std::string::npos)
      << e;
  e = only_error(m + "    tau: 2\n");
  EXPECT_NE(e.find("t.yaml:3: unknown key 'model.guard.tau' (expected one of: enabled, "
                   "time_constant_s, margin, "
                   "alarm_budget_s, min_gain, min_evidence_s, risk_allowance, risk_sigmas)"),
            std::string::npos)
      << e;
  e = only_error("model:\n  guard: on\n");
  EXPECT_NE(e.find("'model.guard': expected a mapping"), std::string::npos) << e;
}

// duration: seconds, 0 = until SIGTERM on every backend, or `plan` (a simulated task's plan).
TEST(Config, DurationSecondsZeroOrPlan) {
  EXPECT_EQ(load_config_string("sim:\n  duration_s: plan\n", "t.yaml").config.sim.duration_s,
            kDurationPlan);
  EXPECT_EQ(load_config_string("sim:\n  duration_s: 0\n", "t.yaml").config.sim.duration_s, 0.0);
  EXPECT_EQ(load_config_string("sim:\n  duration_s: 12.5\n", "t.yaml").config.sim.duration_s, 12.5);
  EXPECT_NE(
      only_error("sim:\n  duration_s: forever\n")
          .find("t.yaml:2: 'sim.duration_s': expected seconds in [0, 86400] (0 = until SIGTERM) "
                "or plan (the task's whole plan), got \"forever\""),
      std::string::npos);
  EXPECT_NE(
      only_error("backend: socketcan\nsim:\n  duration_s: plan\n")
          .find("'sim.duration_s': expected seconds (0 = until SIGTERM): plan needs backend sim"),
      std::string::npos);
}

TEST(Config, MasterLossReactionDefaultsAndShippedConfigs) {
  using tandem::canopen::AbortConnection;
  using tandem::canopen::CommErrorBehaviour;
  const auto d = load_config_string("backend: sim\n", "t.yaml");
  ASSERT_TRUE(d.ok()) << d.errors[0];
  EXPECT_EQ(d.config.can.master_heartbeat_ms, 10);
  EXPECT_EQ(d.config.can.master_loss_reaction.missed_heartbeats, 10);
  EXPECT_EQ(d.config.can.heartbeat_consumer_ms, 100);  // derived
  EXPECT_EQ(d.config.can.master_loss_reaction.abort_connection, AbortConnection::fault_signal);
  EXPECT_EQ(d.config.can.master_loss_reaction.comm_error, CommErrorBehaviour::no_change);
  for (const char* path : {"config/vcan.yaml", "config/robot.yaml"}) {
    const auto r = load_config_file(path);
    for (const auto& e : r.errors) ADD_FAILURE() << path << ": " << e;
    EXPECT_EQ(r.config.can.heartbeat_consumer_ms, 100) << path;
    EXPECT_EQ(r.config.can.master_loss_reaction.abort_connection, AbortConnection::fault_signal);
    EXPECT_EQ(r.config.can.master_loss_reaction.comm_error, CommErrorBehaviour::no_change);
  }
}

TEST(Config, BusLoadIsCheckedAtTheConfiguredBitRate) {
  auto r = load_config_string("loop:\n  period_us: 5000\n", "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_EQ(r.config.can.bitrate_kbps, 1000);
  EXPECT_NEAR(wheel_bus_load(r.config).share, 0.3035, 1e-9);  // 4 drives at 200 Hz
  r = load_config_string("can:\n  bitrate_kbps: 500\n", "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_NEAR(wheel_bus_load(r.config).share, 0.607, 1e-9);
  // 250 kbit/s cannot carry four drives at 200 Hz: refused, naming the field and the load.
  r = load_config_string("can:\n  bitrate_kbps: 250\n", "t.yaml");
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("t.yaml: 'can.bitrate_kbps': 250 kbit/s: expected a wheel bus load "
                             "<= 70 %, got 121.4 % (3100 frames/s, 303.5 kbit/s worst case at "
                             "loop.period_us 5000)"),
            std::string::npos)
      << r.errors[0];
  // ... unless the loop is slower: 100 Hz halves the cyclic part.
  r = load_config_string("can:\n  bitrate_kbps: 500\nloop:\n  period_us: 10000\n", "t.yaml");
  for (const auto& e : r.errors) EXPECT_EQ(e.find("bitrate_kbps"), std::string::npos) << e;
  r = load_config_string("can:\n  bitrate_kbps: 600\n", "t.yaml");
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("'can.bitrate_kbps': expected one of CiA 301's bit rates 10, 20, 50, "
                             "125, 250, 500, 800, 1000, got 600"),
            std::string::npos)
      << r.errors[0];
}

TEST(Config, MasterLossReactionValuesAreRead) {
  using tandem::canopen::AbortConnection;
  using tandem::canopen::CommErrorBehaviour;
  const std::pair<const char*, AbortConnection> aborts[] = {
      {"fault", AbortConnection::fault_signal},
      {"quick_stop", AbortConnection::quick_stop},
      {"disable_voltage", AbortConnection::disable_voltage},
      {"none", AbortConnection::no_action}};
  const std::pair<const char*, CommErrorBehaviour> comms[] = {
      {"no_change", CommErrorBehaviour::no_change},
      {"pre_operational", CommErrorBehaviour::pre_operational},
      {"stopped", CommErrorBehaviour::stopped}};
  for (const auto& [a_name, a] : aborts) {
    for (const auto& [c_name, c] : comms) {
      const auto r = load_config_string(
          std::string("can:\n  master_heartbeat_ms: 20\n  master_loss_reaction:\n"
                      "    missed_heartbeats: 4\n    abort_connection: ") +
              a_name + "\n    comm_error: " + c_name + "\n",
          "t.yaml");
      ASSERT_TRUE(r.ok()) << r.errors[0];
      EXPECT_EQ(r.config.can.master_loss_reaction.abort_connection, a) << a_name;
      EXPECT_EQ(r.config.can.master_loss_reaction.comm_error, c) << c_name;
      EXPECT_EQ(r.config.can.master_heartbeat_ms, 20);
      EXPECT_EQ(r.config.can.heartbeat_consumer_ms, 80);  // 20 ms x 4
    }
  }
}

TEST(Config, MasterLossReactionInvalidChoicesNameFileFieldAndTheAllowedValues) {
  std::string e = only_error("can:\n  master_loss_reaction:\n    abort_connection: brake\n");
  EXPECT_NE(e.find("t.yaml:3: 'can.master_loss_reaction.abort_connection': expected one of "
                   "fault, quick_stop, disable_voltage, none, got \"brake\""),
            std::string::npos)
      << e;
  e = only_error("can:\n  master_loss_reaction:\n    comm_error: 2\n");
  EXPECT_NE(e.find("t.yaml:3: 'can.master_loss_reaction.comm_error': expected one of "
                   "no_change, pre_operational, stopped, got \"2\""),
            std::string::npos)
      << e;
  e = only_error("can:\n  master_loss_reaction:\n    abort: fault\n");
  EXPECT_NE(e.find("t.yaml:3: unknown key 'can.master_loss_reaction.abort' (expected one of: "
                   "missed_heartbeats, abort_connection, comm_error)"),
            std::string::npos)
      << e;
  e = only_error("can:\n  master_loss_reaction: fault\n");
  EXPECT_NE(e.find("'can.master_loss_reaction': expected a mapping"), std::string::npos) << e;
}

// The consumer time is derived, and must exceed the heartbeat period by a lost heartbeat and
// two loop periods (5 ms here).
TEST(Config, ConsumerTimeNeedsAMarginOverTheHeartbeatPeriod) {
  std::string e = only_error("can:\n  master_loss_reaction:\n    missed_heartbeats: 1\n");
  EXPECT_NE(e.find("t.yaml:3: 'can.master_loss_reaction.missed_heartbeats': expected an integer "
                   "in [2, 1000], got \"1\""),
            std::string::npos)
      << e;
  EXPECT_TRUE(load_config_string("can:\n  master_loss_reaction:\n    missed_heartbeats: 2\n",
                                 "t.yaml")
                  .ok());  // 20 ms = 10 + max(10, 2 x 5)
  e = only_error(
      "can:\n  master_heartbeat_ms: 5\n  master_loss_reaction:\n"
      "    missed_heartbeats: 2\n");
  EXPECT_NE(e.find("t.yaml: 'can.master_loss_reaction.missed_heartbeats': expected the drives' "
                   "consumer time (0x1016:01 = can.master_heartbeat_ms x missed_heartbeats) in "
                   "[15, 65535] ms"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("got 2 (10 ms)"), std::string::npos) << e;
  e = only_error(
      "can:\n  master_heartbeat_ms: 1000\n  master_loss_reaction:\n"
      "    missed_heartbeats: 100\n");
  EXPECT_NE(e.find("[2000, 65535] ms"), std::string::npos) << e;
  e = only_error(
      "can:\n  master_heartbeat_ms: 4\n  master_loss_reaction:\n"
      "    missed_heartbeats: 10\n");
  EXPECT_NE(e.find("'can.master_heartbeat_ms': expected at least loop.period_us (5000 us"),
            std::string::npos)
      << e;
}

// An installed config keeps the old key across upgrades: with the value the new keys give it
// still loads, with any other it is refused naming its replacement.
TEST(Config, OldHeartbeatConsumerKeyOnlyWithTheDerivedValue) {
  EXPECT_TRUE(load_config_string("can:\n  heartbeat_consumer_ms: 100\n", "t.yaml").ok());
  const std::string e = only_error("can:\n  heartbeat_consumer_ms: 2000\n");
  EXPECT_NE(e.find("t.yaml:2: 'can.heartbeat_consumer_ms': expected 100 or no such key (the "
                   "drives' consumer time is derived: can.master_heartbeat_ms x "
                   "can.master_loss_reaction.missed_heartbeats = 100 ms), got \"2000\""),
            std::string::npos)
      << e;
  EXPECT_TRUE(load_config_string("can:\n  heartbeat_consumer_ms: 2000\n  master_loss_reaction:\n"
                                 "    missed_heartbeats: 200\n",
                                 "t.yaml")
                  .ok());
  // Not offered as a key in the unknown-key list.
  const std::string u = only_error("can:\n  interfac: can0\n");
  EXPECT_EQ(u.find("heartbeat_consumer_ms"), std::string::npos) << u;
}
