// libFuzzer: every CiA 301 decoder and the SocketCAN error-frame mapping on arbitrary frames.
// Input: 4 bytes id (little-endian, all flag bits reachable), 1 byte length (mod 9: the HAL's
// contract is 0..8, SocketCanBus clips), then up to 8 data bytes, then 1 byte bus state.
// Properties beyond "no crash / no UB": a PDO or heartbeat that decodes re-encodes to the same
// bytes, and the error-frame mapping never leaves `down` nor invents a state for a non-error frame.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "hal/canopen/cia301.hpp"
#include "hal/socketcan/error_frame.hpp"

using namespace tandem;
using canopen::DecodeError;

namespace {
void require(bool ok) {
  if (!ok) std::abort();
}
bool same(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.len == b.len && std::memcmp(a.data, b.data, a.len) == 0;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  hal::CanFrame f;
  f.id = canopen::get_u32(data);
  f.len = static_cast<std::uint8_t>(data[4] % 9);
  const std::size_t n = size - 5 < 8 ? size - 5 : 8;
  std::memcpy(f.data, data + 5, n);
  const auto state = static_cast<hal::BusState>(size > 13 ? data[13] % 5 : 0);

  (void)canopen::classify(f);
  canopen::NmtMessage nmt;
  if (canopen::decode_nmt(f, nmt) == DecodeError::ok) (void)canopen::to_string(nmt.command);
  (void)canopen::decode_sync(f);
  canopen::Heartbeat hb;
  if (canopen::decode_heartbeat(f, hb) == DecodeError::ok) {
    require(same(canopen::encode_heartbeat(hb.node, hb.state), f));
    (void)canopen::to_string(hb.state);
  }
  canopen::Emcy emcy;
  if (canopen::decode_emcy(f, emcy) == DecodeError::ok) (void)canopen::emcy_code_class(emcy.error_code);
  canopen::SdoRequest req;
  if (canopen::decode_sdo_request(f, req) == DecodeError::ok && req.kind == canopen::SdoKind::abort) {
    (void)canopen::sdo_abort_to_string(req.abort_code);
  }
  canopen::SdoResponse rsp;
  const DecodeError re = canopen::decode_sdo_response(f, rsp);
  (void)canopen::to_string(re);
  std::uint8_t node = 0;
  canopen::VelocityRpdo r;
  if (canopen::decode_rpdo1(f, node, r) == DecodeError::ok) require(same(canopen::encode_rpdo1(node, r), f));
  canopen::VelocityTpdo1 t1;
  if (canopen::decode_tpdo1(f, node, t1) == DecodeError::ok) require(same(canopen::encode_tpdo1(node, t1), f));
  canopen::VelocityTpdo2 t2;
  if (canopen::decode_tpdo2(f, node, t2) == DecodeError::ok) require(same(canopen::encode_tpdo2(node, t2), f));

  const socketcan::ErrorFrameEffect e = socketcan::map_error_frame(f, state);
  if (!e.valid) require(e.state == state);
  if (state == hal::BusState::down) require(e.state == hal::BusState::down);
  char buf[16];
  socketcan::describe_error_classes(f.id, buf, sizeof(buf));
  require(std::strlen(buf) < sizeof(buf));
  return 0;
}
