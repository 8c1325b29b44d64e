#pragma once
// An arm joint as a CiA 402 drive (issue 12 item 1): the cyclic PDO mapping and the units.
//
// Mapping (configured by SDO at start-up like the wheels', same COB-IDs per node):
//   RPDO1 0x200+n  cyclic synchronous torque (mode 10), 4 bytes:
//                    controlword 0x6040 (u16) | target torque 0x6071 (i16, per mille of 0x6076)
//                  cyclic synchronous position (mode 8), 6 bytes:
//                    controlword 0x6040 (u16) | target position 0x607A (i32, increments)
//   TPDO1 0x180+n  6 bytes: statusword 0x6041 (u16) | position actual 0x6064 (i32, increments)
//   TPDO2 0x280+n  6 bytes: velocity actual 0x606C (i32, increments/s) | torque actual 0x6077
//                  (i16, per mille of 0x6076)
// Position leads TPDO1 because the impedance law needs it every cycle together with the state;
// velocity and torque are one frame later at worst.
//
// Units (JointDriveUnits): the encoder counts increments_per_rev per MOTOR revolution (0x608F)
// and the gear turns the joint once per gear_ratio motor revolutions (0x6091), so one increment
// is 2 pi / (increments_per_rev * gear_ratio) rad at the joint. Torques are per mille of the
// motor's rated torque 0x6076 (read from the drive at start-up, in mNm), times gear_ratio at the
// joint (an ideal gear: its losses are the joint friction the impedance law already tolerates).
// polarity -1 is a joint whose drive counts against the URDF's axis.
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"

namespace tandem::canopen {

enum class JointMode : std::uint8_t { torque, position };  // CiA 402 modes 10 and 8

struct JointDriveUnits {
  double increments_per_rev = 4096.0;  // 0x608F: encoder increments per motor revolution
  double gear_ratio = 100.0;           // 0x6091: motor revolutions per joint revolution
  double rated_torque_nm = 0.5;        // 0x6076 / 1000: motor rated torque
  std::int8_t polarity = 1;
};

// nullptr when usable, else "field: expected ..." (a string literal).
const char* validate(const JointDriveUnits& u);

double position_rad(const JointDriveUnits& u, std::int32_t increments);
double velocity_radps(const JointDriveUnits& u, std::int32_t increments_per_s);
double torque_nm(const JointDriveUnits& u, std::int16_t per_mille);
// Joint torque -> 0x6071, rounded, saturated to +-max_per_mille (0x6072, the drive's limit,
// <= 32767); NaN gives 0. `saturated` (optional) says whether the limit cut the command.
std::int16_t torque_per_mille(const JointDriveUnits& u, double joint_torque_nm,
                              std::int16_t max_per_mille, bool* saturated = nullptr);
// Joint angle -> 0x607A, rounded, saturated to the i32 range; NaN gives 0.
std::int32_t position_increments(const JointDriveUnits& u, double joint_rad);

struct JointRpdo {
  std::uint16_t controlword = 0;
  std::int16_t target_torque = 0;    // mode 10
  std::int32_t target_position = 0;  // mode 8
};
struct JointTpdo1 {
  std::uint16_t statusword = 0;
  std::int32_t position_actual = 0;
};
struct JointTpdo2 {
  std::int32_t velocity_actual = 0;
  std::int16_t torque_actual = 0;
};

hal::CanFrame encode_joint_rpdo1(std::uint8_t node, JointMode mode, const JointRpdo& p);
hal::CanFrame encode_joint_tpdo1(std::uint8_t node, const JointTpdo1& p);
hal::CanFrame encode_joint_tpdo2(std::uint8_t node, const JointTpdo2& p);
// `node` receives the node id from the COB-ID; a wrong length is malformed, as for the wheels.
DecodeError decode_joint_rpdo1(const hal::CanFrame& f, JointMode mode, std::uint8_t& node,
                               JointRpdo& out);
DecodeError decode_joint_tpdo1(const hal::CanFrame& f, std::uint8_t& node, JointTpdo1& out);
DecodeError decode_joint_tpdo2(const hal::CanFrame& f, std::uint8_t& node, JointTpdo2& out);

// Payload bytes of the RPDO1 in `mode` (what the bus load counts).
constexpr int joint_rpdo1_bytes(JointMode mode) {
  return mode == JointMode::torque ? 4 : 6;
}

}  // namespace tandem::canopen
