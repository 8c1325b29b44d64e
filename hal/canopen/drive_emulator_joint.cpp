// The drive emulator's joint personality (DriveParams::kind = joint): an arm joint's CiA 402
// drive in cyclic synchronous torque (mode 10) or position (mode 8), units as joint_drive.hpp.
//
// Objects (besides the common ones): 0x6071 target torque (i16, per mille of 0x6076, rw, RPDO),
// 0x607A target position (i32, increments, rw, RPDO), 0x6072 max torque (u16, per mille, rw,
// 1..32767), 0x6076 motor rated torque (u32, mNm, ro), 0x6077 torque actual (i16, per mille,
// ro, TPDO); 0x6064 / 0x606C in increments / increments per s; 0x60FF does not exist.
// Model: one rigid joint of inertia J with viscous friction b, plus an external torque tau_ext
// (set_joint_external_torque_nm: 0 unless a plant sets it; hal/sim/joint_plant.hpp puts the
// arm's gravity and a push there, so the emulator itself knows no gravity).
//   CST, enabled: motor torque = 0x6071 clamped to +-0x6072, times rated torque and gear at the
//     joint; J qdd = tau + tau_ext - b qd. 0x6077 reports the motor torque (without tau_ext).
//   CSP, enabled: q follows 0x607A with a first-order lag (time constant), whatever tau_ext is
//     (a stiff position loop); 0x6077 reports the torque that motion takes against tau_ext
//     (J qdd + b qd - tau_ext), clamped to +-0x6072.
//   Quick stop / fault reaction: decelerates at quick_stop_decel_radps2 as the wheels do.
//   Otherwise (not enabled, killed): unpowered, the joint coasts on its friction. tau_ext does
//     not act outside CST enabled: a joint that is not driven is taken as held by its holding
//     brake, so an arm does not fall while its drives boot (and a CSP joint holds anyway).
#include <cmath>

#include "hal/canopen/drive_emulator.hpp"

namespace tandem::canopen {
namespace {

constexpr double kMaxStepS = 0.001;

double clamp_abs(double v, double limit) {
  return v > limit ? limit : (v < -limit ? -limit : v);
}

}  // namespace

bool DriveEmulator::mode_supported(std::int8_t m) const {
  if (params_.kind == DriveKind::joint) {
    return m == static_cast<std::int8_t>(OperationMode::cyclic_sync_torque) ||
           m == static_cast<std::int8_t>(OperationMode::cyclic_sync_position);
  }
  return m == static_cast<std::int8_t>(OperationMode::profile_velocity) ||
         m == static_cast<std::int8_t>(OperationMode::cyclic_sync_velocity);
}

bool DriveEmulator::joint_object(std::uint16_t index) const {
  switch (index) {
    case 0x6071:
    case 0x6072:
    case 0x6076:
    case 0x6077:
    case 0x607A:
    case 0x60FF:
      return params_.kind == DriveKind::joint;
    default:
      return false;
  }
}

std::uint32_t DriveEmulator::joint_sdo_read(std::uint16_t index, std::uint8_t sub,
                                            std::uint32_t& value, std::uint8_t& size) const {
  switch (index) {
    case 0x6071:
      value = static_cast<std::uint16_t>(target_torque_);
      size = 2;
      break;
    case 0x6072:
      value = max_torque_;
      size = 2;
      break;
    case 0x6076:
      value = static_cast<std::uint32_t>(std::lround(params_.joint_units.rated_torque_nm * 1e3));
      size = 4;
      break;
    case 0x6077:
      value = static_cast<std::uint16_t>(torque_actual_);
      size = 2;
      break;
    case 0x607A:
      value = static_cast<std::uint32_t>(target_position_);
      size = 4;
      break;
    default:
      return sdo_abort::kNoObject;  // 0x60FF: a joint drive has no target velocity
  }
  return sub == 0 ? 0 : sdo_abort::kNoSubindex;
}

std::uint32_t DriveEmulator::joint_sdo_write(std::uint16_t index, std::uint8_t sub,
                                             std::uint32_t value, std::uint8_t size) {
  if (index == 0x60FF) return sdo_abort::kNoObject;
  if (sub != 0) return sdo_abort::kNoSubindex;
  const std::uint8_t want = index == 0x6076 || index == 0x607A ? 4 : 2;
  if (index == 0x6076 || index == 0x6077) return sdo_abort::kReadOnly;
  if (size != 0 && size > want) return sdo_abort::kLengthTooHigh;
  if (size != 0 && size < want) return sdo_abort::kLengthTooLow;
  switch (index) {
    case 0x6071:
      target_torque_ = static_cast<std::int16_t>(value & 0xFFFF);
      break;
    case 0x6072:
      if (value == 0 || value > 32767) return sdo_abort::kInvalidValue;
      max_torque_ = static_cast<std::uint16_t>(value);
      break;
    default:  // 0x607A
      target_position_ = static_cast<std::int32_t>(value);
      break;
  }
  return 0;
}

std::int16_t DriveEmulator::joint_torque_limit() const {
  return static_cast<std::int16_t>(max_torque_ > 32767 ? 32767 : max_torque_);
}

void DriveEmulator::integrate_joint(double dt_s) {
  const JointDriveUnits u = joint_axis();
  const bool csp = mode_ == static_cast<std::int8_t>(OperationMode::cyclic_sync_position);
  const bool cst = mode_ == static_cast<std::int8_t>(OperationMode::cyclic_sync_torque);
  const bool enabled = state_ == DriveState::operation_enabled && (csp || cst) && !killed_;
  const bool ramping = !killed_ && (state_ == DriveState::quick_stop_active ||
                                    state_ == DriveState::fault_reaction_active);
  const double j = params_.joint_inertia_kgm2;
  const double b = params_.joint_viscous_nms_per_rad;
  const std::int16_t limit = joint_torque_limit();
  target_radps_ = 0.0;
  double left = dt_s;
  double tau_nm = 0.0;
  while (left > 0.0) {
    const double h = left < kMaxStepS ? left : kMaxStepS;
    left -= h;
    const double v0 = velocity_radps_;
    if (enabled && cst) {
      const auto pm = static_cast<std::int16_t>(
          target_torque_ > limit ? limit : (target_torque_ < -limit ? -limit : target_torque_));
      tau_nm = torque_nm(u, pm);
      velocity_radps_ = v0 + (tau_nm + external_torque_nm_ - b * v0) / j * h;
      position_rad_ += velocity_radps_ * h;
    } else if (enabled && csp) {
      const double q_target = position_rad(u, target_position_);
      const double q1 = q_target + (position_rad_ - q_target) *
                                       std::exp(-h / params_.joint_position_time_constant_s);
      velocity_radps_ = (q1 - position_rad_) / h;
      position_rad_ = q1;
      tau_nm = j * (velocity_radps_ - v0) / h + b * velocity_radps_ - external_torque_nm_;
    } else if (ramping) {
      velocity_radps_ = v0 + clamp_abs(-v0, params_.quick_stop_decel_radps2 * h);
      position_rad_ += 0.5 * (v0 + velocity_radps_) * h;
      tau_nm = j * (velocity_radps_ - v0) / h + b * velocity_radps_;
    } else {
      velocity_radps_ = v0 * std::exp(-b / j * h);  // unpowered: friction only
      position_rad_ += 0.5 * (v0 + velocity_radps_) * h;
      tau_nm = 0.0;
    }
  }
  torque_actual_ = dt_s > 0.0 ? torque_per_mille(u, tau_nm, limit) : torque_actual_;
}

}  // namespace tandem::canopen
