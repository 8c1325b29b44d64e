// `sim.leader_trial` / `tandem run --leader-trial`: a recorded trial CSV as the simulated
// leader's path (app/sim_backend.hpp load_leader_trial, hal/sim/recorded_leader.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/config.hpp"
#include "app/sim/sim_backend.hpp"
#include "hal/sim/dyad_motion.hpp"
#include "sim_fixture.hpp"
#include "support/alloc_counter.hpp"

namespace tandem::app {
namespace {

std::string tmp_path(const std::string& name) {
  return "/tmp/tandem_leader_trial_" + std::to_string(::getpid()) + "_" + name;
}

void write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr) << path;
  std::fputs(text.c_str(), f);
  std::fclose(f);
}

// A minimum-jerk move of dx along x over move_s between rests of rest_s, captured at rate_hz
// (like the real recordings: 120 Hz), positions to the micrometre, with the time origin at t0.
struct Line {
  double rest_s = 1.0, move_s = 2.5, dx = 0.8, rate_hz = 120.0, t0 = 12.0;
  double total_s() const { return 2 * rest_s + move_s; }
  double x(double t) const { return 0.4 + dx * sim::MinJerk::pos((t - rest_s) / move_s); }
  double vx(double t) const { return dx * sim::MinJerk::vel((t - rest_s) / move_s) / move_s; }
  // Rows with capture time in [from_s, to_s) are left out (an occlusion).
  std::string csv(double from_s = -1.0, double to_s = -1.0) const {
    std::string out = "t_s,x_m,y_m,z_m\n";
    const auto n = static_cast<int>(std::lround(total_s() * rate_hz));
    char row[96];
    for (int i = 0; i <= n; ++i) {
      const double t = i / rate_hz;
      if (t >= from_s && t < to_s) continue;
      std::snprintf(row, sizeof row, "%.5f,%.6f,%.6f,%.6f\n", t0 + t, x(t), -0.3, 0.75);
      out += row;
    }
    return out;
  }
};

std::optional<sim::RecordedLeader> load(const std::string& path, std::string& note, std::string& error) {
  return load_leader_trial(path, sim::RecordedLeaderConfig{}, note, error);
}

TEST(LeaderTrial, ResampledRecordingGivesTheAnalyticVelocity) {
  const Line line;
  const std::string path = tmp_path("line.csv");
  write_file(path, line.csv());
  std::string note, error;
  const auto r = load(path, note, error);
  ASSERT_TRUE(r) << error;
  EXPECT_TRUE(note.empty()) << note;
  const sim::RecordedLeaderConfig& c = r->config();
  EXPECT_NEAR(r->duration_s(), c.hold_s + line.total_s() + c.blend_s, 0.01);
  const sim::TablePose start = r->at(0.0);
  EXPECT_NEAR(start.x_m, 0.4, 1e-5);
  EXPECT_EQ(start.vx_mps, 0.0);
  double max_v = 0;
  for (double t = 0.0; t <= line.total_s(); t += 0.01) {
    const sim::TablePose p = r->at(c.hold_s + 0.5 * c.blend_s + t);
    max_v = std::max(max_v, std::abs(p.vx_mps - line.vx(t)));
    EXPECT_NEAR(p.x_m, line.x(t), 1e-3) << t;
    EXPECT_NEAR(p.y_m, -0.3, 1e-9);
  }
  EXPECT_LT(max_v, 0.005);  // peak 0.6 m/s
  std::remove(path.c_str());
}

TEST(LeaderTrial, GapsSplitTheRecordingAndTheLongestSegmentIsUsed) {
  const Line line;
  const std::string path = tmp_path("gap.csv");
  write_file(path, line.csv(0.6, 0.9));  // 0.3 s occlusion > the dataset's 0.1 s max gap
  std::string note, error;
  const auto r = load(path, note, error);
  ASSERT_TRUE(r) << error;
  EXPECT_NE(note.find(path + ": 1 gap(s) longer than 0.100 s split the recording into 2 segments; "
                             "the leader follows the longest, t_s 12.900 .."),
            std::string::npos)
      << note;
  // The segment starts 0.9 s into the line: its first position is still the rest.
  EXPECT_NEAR(r->first_m()[0], 0.4, 1e-5);
  EXPECT_NEAR(r->last_m()[0], 1.2, 1e-5);
  const sim::RecordedLeaderConfig& c = r->config();
  EXPECT_NEAR(r->duration_s(), c.hold_s + line.total_s() - 0.9 + c.blend_s, 0.02);
  std::remove(path.c_str());
}

TEST(LeaderTrial, BadFilesNameTheFileAndLine) {
  std::string note, error;
  EXPECT_FALSE(load(tmp_path("missing.csv"), note, error));
  EXPECT_NE(error.find(tmp_path("missing.csv") + ":0: cannot open file"), std::string::npos) << error;

  const std::string bad = tmp_path("bad.csv");
  write_file(bad, "t_s,x_m,y_m,z_m\n0,0,0,0\n0.005,0,0,0\n0.010,1.0x,0,0\n");
  EXPECT_FALSE(load(bad, note, error));
  EXPECT_NE(error.find(bad + ":4: column x_m = '1.0x', expected a finite number"), std::string::npos)
      << error;
  write_file(bad, "t_s,x_m,y_m\n0,0,0\n");
  EXPECT_FALSE(load(bad, note, error));
  EXPECT_NE(error.find(bad + ":1: missing column 'z_m'"), std::string::npos) << error;
  write_file(bad, "t_s,x_m,y_m,z_m\n0,0,0,0\n");
  EXPECT_FALSE(load(bad, note, error));
  EXPECT_NE(error.find(bad + ": fewer than 2 rows"), std::string::npos) << error;

  Line short_line;
  short_line.rest_s = 0.3;
  short_line.move_s = 1.0;  // 1.6 s
  write_file(bad, short_line.csv());
  EXPECT_FALSE(load(bad, note, error));
  EXPECT_NE(error.find(bad + ": recording of 1.600 s is too short, expected at least 2.000 s"),
            std::string::npos)
      << error;
  // Long enough in total, but no gap-free part is.
  write_file(bad, Line{}.csv(1.5, 2.8));
  EXPECT_FALSE(load(bad, note, error));
  EXPECT_NE(error.find(bad + ": longest gap-free segment, t_s 14.800 .. 16.500 (1.700 s): recording of "
                             "1.700 s is too short"),
            std::string::npos)
      << error;
  std::remove(bad.c_str());
}

TEST(LeaderTrial, ConfigKeyAndStartUpCheck) {
  ConfigResult r = load_config_file("config/sim.yaml");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.config.sim.leader_trial.empty());
  // The key is read from the sim section and only allowed with the sim backend.
  const std::string yaml = "backend: socketcan\nsim:\n  leader_trial: a.csv\n";
  const ConfigResult s = load_config_string(yaml, "t.yaml");
  ASSERT_FALSE(s.ok());
  bool found = false;
  for (const auto& e : s.errors) {
    found = found || e.find("'sim.leader_trial': expected \"\" unless backend is sim") != std::string::npos;
  }
  EXPECT_TRUE(found) << s.errors[0];
  // The command-line option overrides it; a broken file stops the start-up with its line.
  const std::string bad = tmp_path("startup.csv");
  write_file(bad, "t_s,x_m,y_m,z_m\n0,0,0,0\nx,0,0,0\n");
  RunOptions opt;
  opt.leader_trial = bad;
  std::vector<std::string> errors;
  apply_overrides(opt, r.config, errors);
  ASSERT_TRUE(errors.empty());
  std::string error;
  EXPECT_EQ(make_backend(r.config, false, error), nullptr);
  EXPECT_NE(error.find("config/sim.yaml: 'sim.leader_trial': " + bad + ":3: column t_s = 'x'"),
            std::string::npos)
      << error;
  std::remove(bad.c_str());
  const ParsedArgs p = parse_args({"run", "--config", "c.yaml", "--leader-trial", "t.csv"});
  EXPECT_TRUE(p.error.empty()) << p.error;
  EXPECT_EQ(p.run.leader_trial.value_or(""), "t.csv");
  EXPECT_FALSE(parse_args({"run", "--config", "c.yaml", "--leader-trial", ""}).error.empty());
}

// The closed loop on a recorded path, follow and intent mode: to the end without a fault, the
// table ending on the recording's last position.
TEST(LeaderTrial, ClosedLoopFollowsARecordedPath) {
  Line line;
  line.move_s = 3.0;
  const std::string path = tmp_path("loop.csv");
  write_file(path, line.csv());
  for (ctrl::ControlMode mode : {ctrl::ControlMode::follow, ctrl::ControlMode::intent}) {
    Config c = testing::sim_config("forward", kDurationPlan, mode);
    c.sim.leader_trial = path;
    auto sys = testing::make_system(c);
    ASSERT_TRUE(sys);
    const sim::SimWorld& w = testing::robot_of(*sys).world();
    ASSERT_TRUE(w.recorded_leader());
    const double plan_s = w.plan().duration_s;
    EXPECT_EQ(sys->duration_ticks(), static_cast<std::uint64_t>(std::llround((plan_s + 1.0) / 0.005)));
    std::atomic<bool> never{false};
    sys->run(never);
    sys->finish();
    const RunSummary s = sys->summary();
    EXPECT_EQ(s.safety_state, "safe_stop") << testing::fault_list(*sys);
    EXPECT_TRUE(s.faults.empty()) << testing::fault_list(*sys);
    ASSERT_TRUE(s.have_goal);
    EXPECT_LT(s.goal_error_m, 0.05);
    EXPECT_LT(s.rms_interaction_force_n, 40.0);
    // The table really went along the recorded line (0.8 m in x), not the forward plan.
    const sim::TablePose start = w.human_intent_at(0.0);
    EXPECT_NEAR(w.table().position_m.x() - start.x_m, 0.8, 0.05);
  }
  std::remove(path.c_str());
}

// The recorded path is sampled every physics substep on the loop thread (lockstep): no heap
// allocation there either (the dyad-motion path is covered by test_loop_alloc).
class CountWindow final : public TickHook {
 public:
  CountWindow(System& sys, std::uint64_t from, std::uint64_t to) : sys_(sys), from_(from), to_(to) {}
  void before_tick(const TickTiming& t) override {
    if (t.index == from_) tandem::testing::count_allocations_on_this_thread(true);
    if (t.index == to_) {
      tandem::testing::count_allocations_on_this_thread(false);
      running_ = sys_.safety().state() == ctrl::SafetyState::running;
    }
  }
  bool running_at_end() const { return running_; }

 private:
  System& sys_;
  std::uint64_t from_, to_;
  bool running_ = false;
};

TEST(LeaderTrial, NoAllocationOnTheLoopThreadWhileFollowingARecording) {
  Line line;
  line.move_s = 6.0;  // 8 s trial: the run lasts 11.5 s
  const std::string path = tmp_path("alloc.csv");
  write_file(path, line.csv());
  Config c = testing::sim_config("forward", kDurationPlan, ctrl::ControlMode::intent);
  c.sim.leader_trial = path;
  auto sys = testing::make_system(c);
  ASSERT_TRUE(sys);
  CountWindow w(*sys, 300, 2000);  // from rest through the whole move
  sys->set_hook(&w);
  tandem::testing::reset_allocations();
  std::atomic<bool> never{false};
  sys->run(never);
  tandem::testing::count_allocations_on_this_thread(false);
  EXPECT_TRUE(w.running_at_end()) << testing::fault_list(*sys);
  EXPECT_EQ(tandem::testing::allocations(), 0);
  sys->finish();
  std::remove(path.c_str());
}

}  // namespace
}  // namespace tandem::app
