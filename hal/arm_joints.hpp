#pragma once
#include <array>
#include <cstdint>

#include "hal/drive_status.hpp"
#include "hal/status.hpp"

namespace tandem::hal {

inline constexpr int kArms = 2;           // 0 = left, 1 = right
inline constexpr int kJointsPerArm = 7;   // s0 s1 e0 e1 w0 w1 w2 (Baxter)

using JointArray = std::array<double, kJointsPerArm>;

struct JointState {
  std::int64_t stamp_ns = 0;  // when the backend sampled the joints (HAL clock)
  JointArray position_rad{};
  JointArray velocity_radps{};
  JointArray effort_nm{};  // beyond holding the arm against gravity (impedance + interaction)
  // Joints that are drives of their own (CiA 402 on CAN) report each drive's state, so that the
  // safety monitor sees a joint's fault, EMCY or lost heartbeat as it sees a wheel's; arms
  // reached through their own controller (the simulated arms) leave drives_reported false.
  bool drives_reported = false;
  std::array<DriveStatus, kJointsPerArm> drive{};
};

// Low-impedance joint position set-point: tau = K (q_set - q) - D qdot (+ backend gravity comp).
struct JointCommand {
  JointArray position_rad{};
  JointArray stiffness_nm_per_rad{};
  JointArray damping_nms_per_rad{};
};

class ArmJoints {
 public:
  virtual ~ArmJoints() = default;
  virtual Status read(int arm, JointState& out) = 0;
  virtual Status write(int arm, const JointCommand& cmd) = 0;
};

}  // namespace tandem::hal
