#pragma once
// The table and the human leader on the drive side of the CAN bus (issue 12 item 3): the
// simulated world of the lockstep simulator (hal/sim/sim_world.hpp: base kinematics from the
// wheel drives, the table on two grasp springs, the human pulling it along a dyad-motion task)
// coupled to tandem-drive-sim's emulated drives instead of to simulated arms inside a firmware.
// The firmware sees only its CAN buses: the 14 joint drives feel the table through their
// external torque (J^T F), the base moves as the four wheel drives turn.
//
// Start: the world waits until every wheel and joint drive is in operation enabled (before that
// the joints are braked and the firmware holds nothing), then the table is placed in the
// grippers and settled (sim_world.hpp) a slice per call of start_when_enabled(), so that the
// drives keep answering their buses (the whole settle at once stalled them 1.25 s under TCG,
// and the firmware latched its joints' data stale), and the human holds the start for lead_in_s
// (the firmware takes the table's weight and the operator arms it) before the task's plan runs.
// From then on it is advanced at every plant step of the JointDriveSim (attach_world).
//
// Ground truth, scored at every plant step while the plan runs, the lockstep closed-loop
// test's quantities (tests/app/test_closed_loop.cpp): the table's distance and heading from the
// plan's goal at the end, rms base velocity error at the table centre (app/metrics.hpp), and
// the force the table puts on the grippers (rms of the two forces' norms summed, and peak).
// Allocation: at start_when_enabled() only.
#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "app/metrics.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "hal/sim/joint_plant.hpp"
#include "hal/sim/sim_world.hpp"

namespace tandem::drive_sim {

struct WorldArgs {
  std::string task;  // a dyad-motion task name; "" = no world
  std::uint64_t seed = 1;
  int dyad = 0;
  double lead_in_s = 3.0;
  double settle_after_s = 1.0;  // done() this long after the plan's end (the lockstep run: 1 s)
};
// Empty when usable, else "--world-...: expected ..." naming the option.
std::string validate(const WorldArgs& w);

class DriveSideWorld final : public sim::SimClock::Listener {
 public:
  // `wheels`: FL, FR, RL, RR (the firmware's can.node_ids order); a null entry is a wheel that
  // never turns (tests: a base held still). Both arms must be in `joints`.
  DriveSideWorld(const WorldArgs& args, sim::JointDriveSim& joints,
                 const std::array<const canopen::DriveEmulator*, model::kMecanumWheels>& wheels);

  // Call at every pass of the drive loop. Once every drive is enabled: builds the world, then
  // settles it kSettleStepsPerCall steps per call (time frozen, the arms read live), then
  // attaches it with its clock at `now_ns`; true on the call that attached it. `error` when
  // the world cannot be attached (then it never starts).
  static constexpr int kSettleStepsPerCall = 10;  // 5 ms of settling, ~3 ms of a TCG guest
  bool start_when_enabled(std::int64_t now_ns, std::string& error);
  bool started() const { return started_; }
  // The plan has ended and settle_after_s passed.
  bool done() const;

  void advance_to(std::int64_t now_ns) override;

  // One line each: `world start ...`, `world done ...` and, at exit, `world-summary ...`.
  void print_start(std::FILE* out, double t_s) const;
  void print_summary(std::FILE* out, const char* tag, double t_s) const;

 private:
  bool all_enabled() const;

  WorldArgs args_;
  sim::JointDriveSim& joints_;
  std::array<const canopen::DriveEmulator*, model::kMecanumWheels> wheels_;
  sim::TrialPlan plan_;
  std::unique_ptr<sim::SimWorld> world_;
  bool started_ = false;
  app::RmsAccumulator velocity_error_, force_;
  double peak_force_n_ = 0.0;
  double max_stretch_m_ = 0.0;
  double peak_human_force_n_ = 0.0;
};

}  // namespace tandem::drive_sim
