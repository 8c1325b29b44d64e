#include "hal/canopen/joint_drive.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace tandem::canopen {
namespace {

double rad_per_increment(const JointDriveUnits& u) {
  return 2.0 * std::numbers::pi / (u.increments_per_rev * u.gear_ratio);
}

template <typename Int>
Int saturate(double x) {
  if (std::isnan(x)) return 0;
  constexpr double lo = std::numeric_limits<Int>::min();
  constexpr double hi = std::numeric_limits<Int>::max();
  return static_cast<Int>(std::llround(std::fmin(hi, std::fmax(lo, x))));
}

bool positive(double x) {
  return std::isfinite(x) && x > 0.0;
}

}  // namespace

const char* validate(const JointDriveUnits& u) {
  if (!positive(u.increments_per_rev)) return "increments_per_rev: expected a finite number > 0";
  if (!positive(u.gear_ratio)) return "gear_ratio: expected a finite number > 0";
  if (!positive(u.rated_torque_nm)) return "rated_torque_nm: expected a finite number > 0";
  if (u.polarity != 1 && u.polarity != -1) return "polarity: expected 1 or -1";
  return nullptr;
}

double position_rad(const JointDriveUnits& u, std::int32_t increments) {
  return u.polarity * static_cast<double>(increments) * rad_per_increment(u);
}

double velocity_radps(const JointDriveUnits& u, std::int32_t increments_per_s) {
  return u.polarity * static_cast<double>(increments_per_s) * rad_per_increment(u);
}

double torque_nm(const JointDriveUnits& u, std::int16_t per_mille) {
  return u.polarity * static_cast<double>(per_mille) * 1e-3 * u.rated_torque_nm * u.gear_ratio;
}

std::int16_t torque_per_mille(const JointDriveUnits& u, double joint_torque_nm,
                              std::int16_t max_per_mille, bool* saturated) {
  const double want = u.polarity * joint_torque_nm / (u.gear_ratio * u.rated_torque_nm) * 1e3;
  const double limit = std::fabs(static_cast<double>(max_per_mille));
  const bool cut = std::fabs(want) > limit;
  if (saturated != nullptr) *saturated = cut;
  return saturate<std::int16_t>(cut ? std::copysign(limit, want) : want);
}

std::int32_t position_increments(const JointDriveUnits& u, double joint_rad) {
  return saturate<std::int32_t>(u.polarity * joint_rad / rad_per_increment(u));
}

hal::CanFrame encode_joint_rpdo1(std::uint8_t node, JointMode mode, const JointRpdo& p) {
  std::uint8_t d[6] = {};
  put_u16(&d[0], p.controlword);
  if (mode == JointMode::torque) {
    put_u16(&d[2], static_cast<std::uint16_t>(p.target_torque));
  } else {
    put_u32(&d[2], static_cast<std::uint32_t>(p.target_position));
  }
  return encode_pdo(kCobRpdo1 + node, d, static_cast<std::uint8_t>(joint_rpdo1_bytes(mode)));
}

hal::CanFrame encode_joint_tpdo1(std::uint8_t node, const JointTpdo1& p) {
  std::uint8_t d[6] = {};
  put_u16(&d[0], p.statusword);
  put_u32(&d[2], static_cast<std::uint32_t>(p.position_actual));
  return encode_pdo(kCobTpdo1 + node, d, 6);
}

hal::CanFrame encode_joint_tpdo2(std::uint8_t node, const JointTpdo2& p) {
  std::uint8_t d[6] = {};
  put_u32(&d[0], static_cast<std::uint32_t>(p.velocity_actual));
  put_u16(&d[4], static_cast<std::uint16_t>(p.torque_actual));
  return encode_pdo(kCobTpdo2 + node, d, 6);
}

DecodeError decode_joint_rpdo1(const hal::CanFrame& f, JointMode mode, std::uint8_t& node,
                               JointRpdo& out) {
  const DecodeError e =
      check_pdo(f, kCobRpdo1, static_cast<std::uint8_t>(joint_rpdo1_bytes(mode)), node);
  if (e != DecodeError::ok) return e;
  out = JointRpdo{};
  out.controlword = get_u16(&f.data[0]);
  if (mode == JointMode::torque) {
    out.target_torque = static_cast<std::int16_t>(get_u16(&f.data[2]));
  } else {
    out.target_position = static_cast<std::int32_t>(get_u32(&f.data[2]));
  }
  return DecodeError::ok;
}

DecodeError decode_joint_tpdo1(const hal::CanFrame& f, std::uint8_t& node, JointTpdo1& out) {
  const DecodeError e = check_pdo(f, kCobTpdo1, 6, node);
  if (e != DecodeError::ok) return e;
  out.statusword = get_u16(&f.data[0]);
  out.position_actual = static_cast<std::int32_t>(get_u32(&f.data[2]));
  return DecodeError::ok;
}

DecodeError decode_joint_tpdo2(const hal::CanFrame& f, std::uint8_t& node, JointTpdo2& out) {
  const DecodeError e = check_pdo(f, kCobTpdo2, 6, node);
  if (e != DecodeError::ok) return e;
  out.velocity_actual = static_cast<std::int32_t>(get_u32(&f.data[0]));
  out.torque_actual = static_cast<std::int16_t>(get_u16(&f.data[4]));
  return DecodeError::ok;
}

}  // namespace tandem::canopen
