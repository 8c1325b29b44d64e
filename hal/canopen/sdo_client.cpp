#include "hal/canopen/sdo_client.hpp"

namespace tandem::canopen {

const char* to_string(SdoError e) {
  switch (e) {
    case SdoError::ok:
      return "ok";
    case SdoError::timeout:
      return "no SDO response (timeout)";
    case SdoError::aborted:
      return "SDO aborted";
    case SdoError::send_failed:
      return "SDO request could not be sent";
    case SdoError::bad_response:
      return "unexpected SDO response";
    case SdoError::wrong_size:
      return "SDO upload of another size than the object's type";
  }
  return "unknown";
}

SdoResult SdoClient::download(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                              std::uint32_t value, std::uint8_t size) {
  SdoResponse r;
  return transfer(encode_sdo_download_request(node, index, sub, value, size), SdoKind::download,
                  node, index, sub, r);
}

SdoResult SdoClient::upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                            std::uint32_t& value_out, std::uint8_t expected_size) {
  SdoResponse r;
  SdoResult res =
      transfer(encode_sdo_upload_request(node, index, sub), SdoKind::upload, node, index, sub, r);
  if (!res.ok()) return res;
  if (expected_size != 0 && r.size != 0 && r.size != expected_size) {
    res.error = SdoError::wrong_size;
    return res;
  }
  value_out = r.value;
  return res;
}

SdoResult SdoClient::transfer(const hal::CanFrame& request, SdoKind expect, std::uint8_t node,
                              std::uint16_t index, std::uint8_t sub, SdoResponse& response) {
  ++transfers_;
  SdoResult res;
  for (int attempt = 0; attempt <= retries_; ++attempt) {
    res = attempt_transfer(request, expect, node, index, sub, response);
    if (res.error != SdoError::timeout) return res;
  }
  return res;
}

SdoResult SdoClient::attempt_transfer(const hal::CanFrame& request, SdoKind expect,
                                      std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                      SdoResponse& response) {
  SdoResult res;
  if (bus_.send(request) != hal::SendResult::sent) {
    res.error = SdoError::send_failed;
    return res;
  }
  const std::int64_t deadline = clock_.now_ns() + timeout_ns_;
  for (;;) {
    hal::CanFrame f;
    while (bus_.receive(f)) {
      SdoResponse r;
      const bool ours = classify(f).kind == FrameKind::sdo_response && classify(f).node == node;
      if (!ours || decode_sdo_response(f, r) != DecodeError::ok) {
        if (sink_ != nullptr) sink_->on_frame(f);
        continue;
      }
      if (r.index != index || r.subindex != sub) {
        ++stale_responses_;  // a late answer to an earlier, timed-out transfer
        continue;
      }
      if (r.kind == SdoKind::abort) {
        res.error = SdoError::aborted;
        res.abort_code = r.abort_code;
        return res;
      }
      if (r.kind != expect) {
        // The same object answered the other way round: the late acknowledgement of an earlier
        // transfer of it (a retried download's second ack arrives during its read-back upload).
        ++stale_responses_;
        continue;
      }
      response = r;
      return res;
    }
    const std::int64_t now = clock_.now_ns();
    if (now >= deadline) break;
    clock_.sleep_until_ns(now + poll_ns_ < deadline ? now + poll_ns_ : deadline);
  }
  ++timeouts_;
  // Tell the server we gave up (CiA 301 client abort).
  bus_.send(encode_sdo_abort(node, index, sub, sdo_abort::kTimeout, false));
  res.error = SdoError::timeout;
  return res;
}

}  // namespace tandem::canopen
