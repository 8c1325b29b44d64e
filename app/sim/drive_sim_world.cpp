#include "app/sim/drive_sim_world.hpp"

#include <algorithm>
#include <cmath>

#include "hal/sim/dyad_motion.hpp"

namespace tandem::drive_sim {
namespace {

sim::TrialPlan make_plan(const WorldArgs& a) {
  sim::Task task{};
  sim::parse_task(a.task, task);  // validate() checked it
  return sim::plan_trial(task, sim::sample_style(a.seed, a.dyad), sim::Follower::sighted, a.seed);
}

}  // namespace

std::string validate(const WorldArgs& w) {
  sim::Task task{};
  if (!sim::parse_task(w.task, task)) {
    return "--world " + w.task + ": expected a task (" + sim::task_names() + ")";
  }
  if (w.dyad < 0) return "--world-dyad: expected a dyad index >= 0";
  if (!(w.lead_in_s >= 0.0 && w.lead_in_s <= 600.0))
    return "--world-lead-in: expected seconds in [0, 600]";
  return "";
}

DriveSideWorld::DriveSideWorld(
    const WorldArgs& args, sim::JointDriveSim& joints,
    const std::array<const canopen::DriveEmulator*, model::kMecanumWheels>& wheels)
    : args_(args), joints_(joints), wheels_(wheels), plan_(make_plan(args)) {}

bool DriveSideWorld::all_enabled() const {
  for (const canopen::DriveEmulator* w : wheels_) {
    if (w != nullptr && w->state() != canopen::DriveState::operation_enabled) return false;
  }
  return joints_.all_enabled();
}

bool DriveSideWorld::start_when_enabled(std::int64_t now_ns, std::string& error) {
  if (started_) return false;
  if (!world_) {
    if (!all_enabled()) return false;
    const auto lead_in_ns = static_cast<std::int64_t>(std::llround(args_.lead_in_s * 1e9));
    world_ = std::make_unique<sim::SimWorld>(sim::WorldConfig{}, joints_, wheels_, plan_, now_ns,
                                             lead_in_ns, sim::SimWorld::Settle::in_slices);
  }
  if (!world_->settle_some(kSettleStepsPerCall)) return false;
  if (!joints_.attach_world(this, error)) {
    world_.reset();
    return false;
  }
  world_->restart_clock(now_ns);
  started_ = true;
  return true;
}

bool DriveSideWorld::done() const {
  return started_ && world_->elapsed_s() >= plan_.duration_s + args_.settle_after_s;
}

void DriveSideWorld::advance_to(std::int64_t now_ns) {
  if (!started_) return;
  world_->advance_to(now_ns);
  const double t = world_->elapsed_s();
  if (t < 0.0 || t > plan_.duration_s) return;
  // The base's velocity at the table centre against the centre's intended velocity (the
  // lockstep summary's metric, app/metrics.hpp).
  const sim::SimWorld::InBase r = world_->intent_in_base_frame();
  velocity_error_.add(
      app::base_velocity_error_mps(world_->base_twist(), r.x_m, r.y_m, r.vx_mps, r.vy_mps));
  const double f = world_->interaction_force_n(0).norm() + world_->interaction_force_n(1).norm();
  force_.add(f);
  peak_force_n_ = std::max(peak_force_n_, f);
  max_stretch_m_ =
      std::max({max_stretch_m_, world_->grasp_stretch_m(0), world_->grasp_stretch_m(1)});
  peak_human_force_n_ = std::max(peak_human_force_n_, world_->human_force_n().norm());
}

void DriveSideWorld::print_start(std::FILE* out, double t_s) const {
  std::fprintf(out,
               "world start t=%.3f task=%s seed=%llu dyad=%d lead_in_s=%.1f plan_duration_s=%.2f\n",
               t_s, args_.task.c_str(), static_cast<unsigned long long>(args_.seed), args_.dyad,
               args_.lead_in_s, plan_.duration_s);
  std::fflush(out);
}

void DriveSideWorld::print_summary(std::FILE* out, const char* tag, double t_s) const {
  if (!started_) {
    std::fprintf(out, "%s t=%.3f started=0\n", tag, t_s);
    std::fflush(out);
    return;
  }
  const double goal_m = world_->goal_error_m();
  const double yaw = world_->goal_yaw_error_rad();
  const model::BaseTwist& tw = world_->base_twist();
  std::fprintf(out,
               "%s t=%.3f started=1 elapsed_s=%.2f plan_duration_s=%.2f goal_error_m=%.4f "
               "goal_yaw_error_rad=%.4f rms_base_velocity_error_mps=%.4f "
               "rms_interaction_force_n=%.2f peak_interaction_force_n=%.2f "
               "max_grasp_stretch_m=%.4f peak_human_force_n=%.1f final_base_speed_mps=%.4f "
               "samples=%llu\n",
               tag, t_s, world_->elapsed_s(), plan_.duration_s, goal_m, yaw, velocity_error_.rms(),
               force_.rms(), peak_force_n_, max_stretch_m_, peak_human_force_n_,
               std::hypot(tw.vx_mps, tw.vy_mps),
               static_cast<unsigned long long>(velocity_error_.count()));
  std::fflush(out);
}

}  // namespace tandem::drive_sim
