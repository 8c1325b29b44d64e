// Operator arming on the simulated robot (issue 13): the drives are enabled only after an arm
// command that the monitor accepts; disarm, e-stop, reset and the dead-man behave as documented
// in app/tick.hpp. The operator here is a script of commands at given ticks (lockstep, so the
// same run every time); the control socket has its own test (tests/app/test_control_socket.cpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <string>
#include <vector>

#include "sim_fixture.hpp"

using namespace tandem;
using namespace tandem::app;
using namespace tandem::app::testing;

namespace {

struct Step {
  std::uint64_t tick;
  hal::OperatorCommand command = hal::OperatorCommand::none;
  int estop = -1;        // -1 = unchanged, 0 = released, 1 = pressed
  int enable_held = -1;  // -1 = unchanged
};

struct Answer {
  std::uint64_t tick;
  hal::OperatorCommand command;
  bool accepted;
  std::string reason;
  hal::ArmState state;  // after the tick that answered
};

// Scripted by tick (the published status carries it). Records every answer and, per tick, the
// arm state and whether any drive was enabled.
class ScriptOperator final : public hal::OperatorInput {
 public:
  ScriptOperator(System& sys, std::vector<Step> steps) : sys_(sys), steps_(std::move(steps)) {
    answers.reserve(64);
    states.reserve(1 << 14);
  }
  hal::Status read(hal::OperatorInputs& out) override {
    out = hal::OperatorInputs{};
    const std::uint64_t t = next_tick_;
    for (const Step& s : steps_) {
      if (s.tick != t) continue;
      if (s.command != hal::OperatorCommand::none) out.command = s.command;
      if (s.estop >= 0) estop_ = s.estop == 1;
      if (s.enable_held >= 0) enable_ = s.enable_held == 1;
    }
    out.estop = estop_;
    out.enable_held = enable_;
    return hal::Status::ok;
  }
  void publish(const hal::OperatorStatus& s) override {
    next_tick_ = s.tick + 1;
    if (s.answered != answered_) {
      answered_ = s.answered;
      answers.push_back({s.tick, s.last_command, s.last_accepted, s.last_reason, s.state});
    }
    states.push_back(s.state);
    bool any = false;
    auto& robot = robot_of(sys_);
    for (int w = 0; w < 4; ++w) {
      any = any || robot.drive(w).drive().state() == canopen::DriveState::operation_enabled;
    }
    enabled.push_back(any);
  }
  std::vector<Answer> answers;
  std::vector<hal::ArmState> states;
  std::vector<bool> enabled;  // per tick: some drive in operation enabled

 private:
  System& sys_;
  std::vector<Step> steps_;
  std::uint64_t next_tick_ = 0;
  std::uint32_t answered_ = 0;
  bool estop_ = false, enable_ = true;
};

struct ArmRun {
  std::unique_ptr<System> sys;
  std::unique_ptr<ScriptOperator> op;
};

// A person who holds the table still (a recorded trial of 30 s at rest), so that standing
// disarmed for a while is no fault of its own.
std::string standing_trial() {
  const std::string path =
      ::testing::TempDir() + "tandem_arming_still_" + std::to_string(::getpid()) + ".csv";
  std::FILE* f = std::fopen(path.c_str(), "w");
  EXPECT_NE(f, nullptr) << path;
  if (f == nullptr) return path;
  std::fputs("t_s,x_m,y_m,z_m\n", f);
  for (int i = 0; i <= 3000; ++i) std::fprintf(f, "%.3f,0.400000,-0.300000,0.750000\n", i * 0.01);
  std::fclose(f);
  return path;
}

ArmRun run_script(std::vector<Step> steps, double duration_s = 8.0, bool end_when_stopped = true) {
  Config c = sim_config("forward", duration_s);
  c.sim.leader_trial = standing_trial();
  if (!end_when_stopped) {  // an operator who can reset: the socket's run semantics
    c.operator_input.input = OperatorKind::socket;
    c.operator_input.socket_path =
        ::testing::TempDir() + "tandem_arming_" + std::to_string(::getpid()) + ".sock";
  }
  ArmRun r;
  r.sys = make_system(c);
  if (!r.sys) return r;
  r.op = std::make_unique<ScriptOperator>(*r.sys, std::move(steps));
  r.sys->tick().set_operator(r.op.get());
  std::atomic<bool> stop{false};
  r.sys->run(stop);
  r.sys->finish();
  return r;
}

std::uint64_t first_enabled_tick(const ScriptOperator& op) {
  for (std::size_t i = 0; i < op.enabled.size(); ++i) {
    if (op.enabled[i]) return i;
  }
  return ~0ull;
}

const Answer* answer_at(const ScriptOperator& op, std::uint64_t tick) {
  for (const Answer& a : op.answers) {
    if (a.tick == tick) return &a;
  }
  return nullptr;
}

}  // namespace

// Today's main enabled the drives as soon as the checks passed.
TEST(Arming, NoDriveIsEnabledWithoutAnArmCommand) {
  ArmRun r = run_script({}, 3.0);
  ASSERT_TRUE(r.sys);
  EXPECT_EQ(first_enabled_tick(*r.op), ~0ull);
  EXPECT_EQ(r.sys->tick().metrics().running_ticks, 0u);
  EXPECT_EQ(r.op->states[400], hal::ArmState::ready) << fault_list(*r.sys);
  // The end of the run stops a robot that never armed without enabling anything.
  EXPECT_EQ(r.op->states.back(), hal::ArmState::disarmed);
  EXPECT_TRUE(r.sys->summary().faults.empty()) << fault_list(*r.sys);
}

TEST(Arming, ArmIsRefusedUntilReadyThenEnablesTheDrives) {
  ArmRun r = run_script({{0, hal::OperatorCommand::arm}, {200, hal::OperatorCommand::arm}}, 4.0);
  ASSERT_TRUE(r.sys);
  const Answer* early = answer_at(*r.op, 0);
  ASSERT_NE(early, nullptr);
  EXPECT_FALSE(early->accepted);
  EXPECT_EQ(early->reason, "not ready: checks not passing");
  const Answer* later = answer_at(*r.op, 200);
  ASSERT_NE(later, nullptr);
  EXPECT_TRUE(later->accepted) << later->reason;
  EXPECT_EQ(later->state, hal::ArmState::armed);
  EXPECT_GT(first_enabled_tick(*r.op), 200u);  // not one tick before the accepted arm
  EXPECT_NE(first_enabled_tick(*r.op), ~0ull);
  EXPECT_GT(r.sys->tick().metrics().running_ticks, 0u);
}

// Disarm ramps to a stop, the drives go off and the robot is ready again; a second arm works.
TEST(Arming, DisarmStopsAndAReArmWorks) {
  ArmRun r = run_script({{100, hal::OperatorCommand::arm},
                         {400, hal::OperatorCommand::disarm},
                         {700, hal::OperatorCommand::arm}},
                        5.0);
  ASSERT_TRUE(r.sys);
  const Answer* d = answer_at(*r.op, 400);
  ASSERT_NE(d, nullptr);
  EXPECT_TRUE(d->accepted);
  EXPECT_EQ(d->state, hal::ArmState::stopping);
  // 0.5 s ramp = 100 ticks, then disabled and back to ready well before tick 700.
  EXPECT_EQ(r.op->states[650], hal::ArmState::ready);
  EXPECT_FALSE(r.op->enabled[650]);
  const Answer* again = answer_at(*r.op, 700);
  ASSERT_NE(again, nullptr);
  EXPECT_TRUE(again->accepted) << again->reason;
  EXPECT_TRUE(r.op->enabled[750]);
  EXPECT_TRUE(r.sys->summary().faults.empty()) << fault_list(*r.sys);
}

// E-stop is a fault; arm is refused while it is latched, reset is refused while the button is
// still pressed, and after release + reset the robot is only ready (reset never arms).
TEST(Arming, EstopLatchesAndOnlyResetAfterReleaseClearsIt) {
  ArmRun r = run_script({{100, hal::OperatorCommand::arm},
                         {300, hal::OperatorCommand::none, 1},
                         {500, hal::OperatorCommand::reset},
                         {510, hal::OperatorCommand::arm},
                         {600, hal::OperatorCommand::none, 0},
                         {610, hal::OperatorCommand::reset},
                         {700, hal::OperatorCommand::arm}},
                        5.0, false);
  ASSERT_TRUE(r.sys);
  EXPECT_EQ(r.op->states[450], hal::ArmState::fault);
  EXPECT_FALSE(r.op->enabled[450]);
  const Answer* reset_pressed = answer_at(*r.op, 500);
  ASSERT_NE(reset_pressed, nullptr);
  EXPECT_FALSE(reset_pressed->accepted);
  EXPECT_EQ(reset_pressed->reason, "e-stop still pressed");
  const Answer* arm_fault = answer_at(*r.op, 510);
  ASSERT_NE(arm_fault, nullptr);
  EXPECT_FALSE(arm_fault->accepted);
  const Answer* reset_ok = answer_at(*r.op, 610);
  ASSERT_NE(reset_ok, nullptr);
  EXPECT_TRUE(reset_ok->accepted) << reset_ok->reason;
  EXPECT_EQ(r.op->states[650], hal::ArmState::ready);
  EXPECT_FALSE(r.op->enabled[650]);
  const Answer* rearm = answer_at(*r.op, 700);
  ASSERT_NE(rearm, nullptr);
  EXPECT_TRUE(rearm->accepted) << rearm->reason;
  EXPECT_TRUE(r.op->enabled[800]);
  // Nothing lost: the cleared e-stop stays in the summary, with the operator's record.
  const RunSummary s = r.sys->summary();
  ASSERT_EQ(s.faults_cleared.size(), 1u);
  EXPECT_EQ(s.faults_cleared[0], "operator_estop @300");
  EXPECT_EQ(s.operator_input.arms, 2u);
  EXPECT_EQ(s.operator_input.resets, 1u);
  EXPECT_EQ(s.operator_input.refused, 2u);
  EXPECT_NE(to_json(s).find("\"faults_cleared\": [\"operator_estop @300\"]"), std::string::npos);
}

// A reset pressed while an e-stop's ramp is still running is refused with that reason (it was
// "nothing to reset", which sent the HIL's operator away); once the stop is complete it clears.
TEST(Arming, ResetDuringTheStopRampSaysWhy) {
  ArmRun r = run_script({{100, hal::OperatorCommand::arm},
                         {300, hal::OperatorCommand::none, 1},
                         {302, hal::OperatorCommand::none, 0},
                         {305, hal::OperatorCommand::reset},
                         {600, hal::OperatorCommand::reset}},
                        5.0, false);
  ASSERT_TRUE(r.sys);
  const Answer* early = answer_at(*r.op, 305);
  ASSERT_NE(early, nullptr);
  EXPECT_FALSE(early->accepted);
  EXPECT_EQ(early->reason, "stopping: reset once the stop is complete");
  const Answer* later = answer_at(*r.op, 600);
  ASSERT_NE(later, nullptr);
  EXPECT_TRUE(later->accepted) << later->reason;
  EXPECT_EQ(r.op->states[650], hal::ArmState::ready);
}

// Letting go of the enable button while armed is a disarm; arming without holding it is refused.
TEST(Arming, DeadManReleaseDisarms) {
  ArmRun r = run_script({{100, hal::OperatorCommand::arm},
                         {300, hal::OperatorCommand::none, -1, 0},
                         {500, hal::OperatorCommand::arm}},
                        4.0);
  ASSERT_TRUE(r.sys);
  EXPECT_EQ(r.op->states[350], hal::ArmState::stopping);
  EXPECT_EQ(r.op->states[450], hal::ArmState::ready);
  const Answer* a = answer_at(*r.op, 500);
  ASSERT_NE(a, nullptr);
  EXPECT_FALSE(a->accepted);
  EXPECT_EQ(a->reason, "enable button not held");
  EXPECT_TRUE(r.sys->summary().faults.empty()) << fault_list(*r.sys);
}
