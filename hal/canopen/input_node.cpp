#include "hal/canopen/input_node.hpp"

#include <initializer_list>
#include <utility>

namespace tandem::canopen {

void CanInputNode::on_frame(const hal::CanFrame& f) {
  const CobId c = classify(f);
  if (c.node != config_.node_id) return;
  const std::int64_t stamp = f.stamp_ns != 0 ? f.stamp_ns : clock_.now_ns();
  if (c.kind == FrameKind::tpdo1 && f.len >= 1) {
    inputs_ = f.data[0];
    tpdo_seen_ = true;
    last_tpdo_ns_ = stamp;
    nmt_ = NmtState::operational;  // PDOs flow only in operational (CiA 301): no need to wait
                                   // for the next heartbeat to say so
  } else if (c.kind == FrameKind::heartbeat) {
    Heartbeat h;
    if (decode_heartbeat(f, h) != DecodeError::ok) return;
    nmt_ = h.state;
    heartbeat_seen_ = true;
    last_heartbeat_ns_ = stamp;
  }
}

hal::Status CanInputNode::read(hal::OperatorInputs& out) {
  out = hal::OperatorInputs{};
  const std::int64_t now = clock_.now_ns();
  const bool alive = heartbeat_seen_ && now - last_heartbeat_ns_ <= config_.heartbeat_timeout_ns &&
                     nmt_ == NmtState::operational && tpdo_seen_ &&
                     now - last_tpdo_ns_ <= config_.tpdo_timeout_ns;
  if (!alive) {
    out.estop = true;
    out.enable_held = false;
    consumed_ = 0;
    return hal::Status::failed;
  }
  out.estop = (inputs_ & panel::kEstopReleased) == 0;
  out.enable_held = (inputs_ & panel::kEnableHeld) != 0;
  // One command per read, on a rising edge; a button held down is one press. Disarm first: of
  // two presses in the same instant the safer one wins (the other stays pending).
  const std::uint8_t pressed = inputs_ & (panel::kArm | panel::kReset | panel::kDisarm);
  consumed_ &= pressed;  // released buttons can be pressed again
  const std::uint8_t fresh = pressed & static_cast<std::uint8_t>(~consumed_);
  for (const auto& [bit, cmd] : {std::pair{panel::kDisarm, hal::OperatorCommand::disarm},
                                 std::pair{panel::kReset, hal::OperatorCommand::reset},
                                 std::pair{panel::kArm, hal::OperatorCommand::arm}}) {
    if ((fresh & bit) != 0) {
      consumed_ |= bit;
      out.command = cmd;
      break;
    }
  }
  return hal::Status::ok;
}

void InputNodeEmulator::set_inputs(std::uint8_t bits, std::int64_t now_ns) {
  if (bits == inputs_) return;
  inputs_ = bits;
  if (nmt_ == NmtState::operational) send_tpdo();
  (void)now_ns;
}

void InputNodeEmulator::send_tpdo() {
  hal::CanFrame f;
  f.id = kCobTpdo1 + node_;
  f.len = 1;
  f.data[0] = inputs_;
  bus_.send(f);
}

void InputNodeEmulator::on_frame(const hal::CanFrame& f, std::int64_t now_ns) {
  NmtMessage m;
  if (classify(f).kind != FrameKind::nmt || decode_nmt(f, m) != DecodeError::ok) return;
  if (m.node != 0 && m.node != node_) return;
  switch (m.command) {
    case NmtCommand::start:
      nmt_ = NmtState::operational;
      send_tpdo();
      break;
    case NmtCommand::stop:
      nmt_ = NmtState::stopped;
      break;
    case NmtCommand::enter_pre_operational:
      nmt_ = NmtState::pre_operational;
      break;
    case NmtCommand::reset_node:
    case NmtCommand::reset_communication:
      booted_ = false;
      nmt_ = NmtState::boot_up;
      next_ns_ = now_ns;
      break;
  }
}

void InputNodeEmulator::advance_to(std::int64_t now_ns) {
  if (!booted_) {
    bus_.send(encode_heartbeat(node_, NmtState::boot_up));
    booted_ = true;
    nmt_ = NmtState::pre_operational;
    next_ns_ = now_ns + period_ns_;
    return;
  }
  if (now_ns < next_ns_) return;
  next_ns_ = now_ns + period_ns_;
  bus_.send(encode_heartbeat(node_, nmt_));
  if (nmt_ == NmtState::operational) send_tpdo();
}

}  // namespace tandem::canopen
