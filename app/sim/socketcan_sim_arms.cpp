#include "app/sim/socketcan_sim_arms.hpp"

#include <algorithm>
#include <array>

#include "app/backend_registry.hpp"
#include "hal/sim/sim_arms.hpp"
#include "hal/sim/sim_world.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::app {
namespace {

class SocketCanSimArms final : public SimulatedArms {
 public:
  SocketCanSimArms(const Config& c, hal::Clock& clock)
      : substep_ns_(c.sim.substep_ns),
        push_(c.hil_push),
        gripper_offset_m_(c.estimator.gripper_offset_m),
        arms_(clock, sim::SimArmsConfig{},
              {sim::nominal_arm_configuration(model::Arm::left),
               sim::nominal_arm_configuration(model::Arm::right)}) {}

  hal::ArmJoints& arms() override { return arms_; }
  void start(std::int64_t now_ns) override {
    last_arm_ns_ = now_ns;
    start_ns_ = now_ns;
  }
  // Physics up to now. Nothing holds the other end; the only external torque is the scripted
  // push (hil_push), if configured.
  void advance_to(std::int64_t now) override {
    std::array<model::JointVector, hal::kArms> tau_ext{model::JointVector::Zero(),
                                                       model::JointVector::Zero()};
    // Catch-up is bounded: after a stall the simulated arms jump over what is beyond
    // kMaxCatchUpSteps substeps (counted) instead of one tick integrating seconds of physics.
    if ((now - last_arm_ns_) / substep_ns_ > kMaxCatchUpSteps) {
      const std::int64_t keep = kMaxCatchUpSteps * substep_ns_;
      catch_up_skipped_ns_ += now - last_arm_ns_ - keep;
      last_arm_ns_ = now - keep;
    }
    // The grippers' Jacobians are taken once per call and held over its substeps (the arms move
    // well under a millimetre in one tick): the push's were 10 of the tick's 14 chain walks,
    // and under QEMU's TCG (the HIL) trigonometry dominated a tick that no longer fit 5 ms.
    bool have_jacobians = false;
    std::array<Eigen::Matrix<double, 7, 3>, hal::kArms> jt;
    while (now - last_arm_ns_ >= substep_ns_) {
      const double share =
          push_.enabled() ? push_share(static_cast<double>(last_arm_ns_ - start_ns_) * 1e-9) : 0.0;
      if (share != 0.0 && !have_jacobians) {
        linear_jacobians_transposed(jt);
        have_jacobians = true;
      }
      push_torques(share, jt, tau_ext);
      arms_.step(static_cast<double>(substep_ns_) * 1e-9, tau_ext);
      last_arm_ns_ += substep_ns_;
    }
  }
  double catch_up_skipped_ms() const override {
    return static_cast<double>(catch_up_skipped_ns_) * 1e-6;
  }

 private:
  // Share of hil_push.force_n at t_s after start(): linear ramps up from start_s, down to stop_s.
  double push_share(double t_s) const {
    if (t_s <= push_.start_s || t_s >= push_.stop_s) return 0.0;
    if (push_.ramp_s <= 0.0) return 1.0;
    const double up = (t_s - push_.start_s) / push_.ramp_s;
    const double down = (push_.stop_s - t_s) / push_.ramp_s;
    return std::min(1.0, std::min(up, down));
  }
  // J^T of each gripper's linear rows at the current joint angles (URDF base frame).
  void linear_jacobians_transposed(std::array<Eigen::Matrix<double, 7, 3>, hal::kArms>& jt) const {
    for (int a = 0; a < hal::kArms; ++a) {
      const model::Jacobian6x7 jac = model::gripper_jacobian(
          static_cast<model::Arm>(a), arms_.position_rad(a), gripper_offset_m_);
      jt[static_cast<std::size_t>(a)] = jac.topRows<3>().transpose();
    }
  }
  // The push enters each arm as tau = J^T F, as the world's grasp force does in the sim backend.
  void push_torques(double share, const std::array<Eigen::Matrix<double, 7, 3>, hal::kArms>& jt,
                    std::array<model::JointVector, hal::kArms>& tau) const {
    if (share == 0.0) {
      for (model::JointVector& t : tau) t.setZero();
      return;
    }
    const Eigen::Vector3d f(share * push_.force_n[0], share * push_.force_n[1],
                            share * push_.force_n[2]);
    for (std::size_t a = 0; a < tau.size(); ++a) tau[a] = jt[a] * f;
  }

  std::int64_t substep_ns_;
  HilPushConfig push_;
  double gripper_offset_m_;
  std::int64_t last_arm_ns_ = 0;
  static constexpr std::int64_t kMaxCatchUpSteps = 20;  // 20 ms of arm physics per tick at most
  std::int64_t catch_up_skipped_ns_ = 0;
  std::int64_t start_ns_ = 0;
  sim::SimArms arms_;
};

}  // namespace

std::unique_ptr<SimulatedArms> make_socketcan_sim_arms(const Config& c, hal::Clock& clock) {
  return std::make_unique<SocketCanSimArms>(c, clock);
}

void register_socketcan_sim_backend() {
  register_backend({Backend::socketcan,
                    [](const Config& c, bool realtime, std::string& error) {
                      return make_socketcan_backend(c, realtime, error, make_socketcan_sim_arms);
                    },
                    nullptr});
}

}  // namespace tandem::app
