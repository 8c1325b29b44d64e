#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "hal/canopen/cia301.hpp"

namespace tandem::canopen {
namespace {

std::vector<std::uint8_t> bytes(const CanFrame& f) {
  return {f.data, f.data + f.len};
}

CanFrame frame(std::uint32_t id, std::vector<std::uint8_t> d) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(d.size());
  if (!d.empty()) std::memcpy(f.data, d.data(), d.size());
  return f;
}

TEST(Cia301Nmt, EncodesStartAllAndResetNode) {
  const CanFrame f = encode_nmt(NmtCommand::start, 0);
  EXPECT_EQ(f.id, 0x000U);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x01, 0x00}));
  EXPECT_EQ(bytes(encode_nmt(NmtCommand::reset_node, 3)), (std::vector<std::uint8_t>{0x81, 0x03}));
  EXPECT_EQ(bytes(encode_nmt(NmtCommand::reset_communication, 4)),
            (std::vector<std::uint8_t>{0x82, 0x04}));
  EXPECT_EQ(bytes(encode_nmt(NmtCommand::stop, 2)), (std::vector<std::uint8_t>{0x02, 0x02}));
  EXPECT_EQ(bytes(encode_nmt(NmtCommand::enter_pre_operational, 1)),
            (std::vector<std::uint8_t>{0x80, 0x01}));
}

TEST(Cia301Nmt, DecodeRoundTripAndErrors) {
  NmtMessage m;
  ASSERT_EQ(decode_nmt(encode_nmt(NmtCommand::stop, 5), m), DecodeError::ok);
  EXPECT_EQ(m.command, NmtCommand::stop);
  EXPECT_EQ(m.node, 5);
  EXPECT_EQ(decode_nmt(frame(0x000, {0x01}), m), DecodeError::wrong_length);
  EXPECT_EQ(decode_nmt(frame(0x000, {0x03, 0x00}), m), DecodeError::bad_command);
  EXPECT_EQ(decode_nmt(frame(0x000, {0x01, 0x80}), m), DecodeError::bad_node_id);
  EXPECT_EQ(decode_nmt(frame(0x001, {0x01, 0x00}), m), DecodeError::wrong_cob_id);
  CanFrame rtr = encode_nmt(NmtCommand::start, 0);
  rtr.id |= CanFrame::kRtrFlag;
  EXPECT_EQ(decode_nmt(rtr, m), DecodeError::bad_frame_type);
}

TEST(Cia301Sync, EmptyFrameAndCounter) {
  const CanFrame s = encode_sync();
  EXPECT_EQ(s.id, 0x080U);
  EXPECT_EQ(s.len, 0);
  EXPECT_EQ(decode_sync(s), DecodeError::ok);
  EXPECT_EQ(decode_sync(frame(0x080, {7})), DecodeError::ok);
  EXPECT_EQ(decode_sync(frame(0x080, {7, 8})), DecodeError::wrong_length);
  EXPECT_EQ(decode_sync(frame(0x081, {})), DecodeError::wrong_cob_id);
}

TEST(Cia301Heartbeat, BootUpAndStates) {
  const CanFrame boot = encode_heartbeat(3, NmtState::boot_up);
  EXPECT_EQ(boot.id, 0x703U);
  EXPECT_EQ(bytes(boot), (std::vector<std::uint8_t>{0x00}));
  EXPECT_EQ(bytes(encode_heartbeat(1, NmtState::operational)), (std::vector<std::uint8_t>{0x05}));
  EXPECT_EQ(bytes(encode_heartbeat(1, NmtState::pre_operational)),
            (std::vector<std::uint8_t>{0x7F}));
  EXPECT_EQ(bytes(encode_heartbeat(1, NmtState::stopped)), (std::vector<std::uint8_t>{0x04}));
  Heartbeat h;
  ASSERT_EQ(decode_heartbeat(frame(0x77F, {0x7F}), h), DecodeError::ok);
  EXPECT_EQ(h.node, 127);
  EXPECT_EQ(h.state, NmtState::pre_operational);
  EXPECT_EQ(decode_heartbeat(frame(0x705, {0x05, 0x00}), h), DecodeError::wrong_length);
  EXPECT_EQ(decode_heartbeat(frame(0x705, {0x85}), h), DecodeError::bad_value);
  EXPECT_EQ(decode_heartbeat(frame(0x700, {0x05}), h), DecodeError::wrong_cob_id);
}

TEST(Cia301Emcy, DecodesCodeRegisterAndVendorBytes) {
  Emcy e;
  ASSERT_EQ(decode_emcy(frame(0x082, {0x10, 0x23, 0x03, 1, 2, 3, 4, 5}), e), DecodeError::ok);
  EXPECT_EQ(e.node, 2);
  EXPECT_EQ(e.error_code, 0x2310);
  EXPECT_EQ(e.error_register, 0x03);
  EXPECT_EQ(e.vendor[4], 5);
  EXPECT_STREQ(emcy_code_class(e.error_code), "current");
  EXPECT_STREQ(emcy_code_class(0x8130), "communication");
  EXPECT_STREQ(emcy_code_class(0x4210), "temperature");
  EXPECT_STREQ(emcy_code_class(0x0000), "error reset / no error");
  EXPECT_EQ(decode_emcy(frame(0x082, {0x10, 0x23, 0x03}), e), DecodeError::wrong_length);
  EXPECT_EQ(decode_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), e), DecodeError::wrong_cob_id);
  Emcy out{};
  out.node = 4;
  out.error_code = 0x8130;
  out.error_register = 0x11;
  const CanFrame f = encode_emcy(out);
  EXPECT_EQ(f.id, 0x084U);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x30, 0x81, 0x11, 0, 0, 0, 0, 0}));
}

TEST(Cia301Sdo, DownloadTwoBytesIsByteExact) {
  const CanFrame req = encode_sdo_download_request(5, 0x1017, 0x00, 0x01F4, 2);
  EXPECT_EQ(req.id, 0x605U);
  EXPECT_EQ(bytes(req), (std::vector<std::uint8_t>{0x2B, 0x17, 0x10, 0x00, 0xF4, 0x01, 0, 0}));
  const CanFrame ack = encode_sdo_download_response(5, 0x1017, 0x00);
  EXPECT_EQ(ack.id, 0x585U);
  EXPECT_EQ(bytes(ack), (std::vector<std::uint8_t>{0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}));
}

TEST(Cia301Sdo, DownloadOneAndFourBytes) {
  EXPECT_EQ(bytes(encode_sdo_download_request(1, 0x6060, 0, 9, 1)),
            (std::vector<std::uint8_t>{0x2F, 0x60, 0x60, 0x00, 0x09, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_sdo_download_request(1, 0x1016, 1, 0x007F0064, 4)),
            (std::vector<std::uint8_t>{0x23, 0x16, 0x10, 0x01, 0x64, 0x00, 0x7F, 0x00}));
  // Bytes beyond the declared size are zero on the wire.
  EXPECT_EQ(bytes(encode_sdo_download_request(1, 0x6060, 0, 0xAABBCC09, 1)),
            (std::vector<std::uint8_t>{0x2F, 0x60, 0x60, 0x00, 0x09, 0, 0, 0}));
}

TEST(Cia301Sdo, UploadRequestAndFourByteResponse) {
  EXPECT_EQ(bytes(encode_sdo_upload_request(2, 0x1000, 0)),
            (std::vector<std::uint8_t>{0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}));
  const CanFrame r = encode_sdo_upload_response(2, 0x1000, 0, 0x00020192, 4);
  EXPECT_EQ(r.id, 0x582U);
  EXPECT_EQ(bytes(r), (std::vector<std::uint8_t>{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  EXPECT_EQ(encode_sdo_upload_response(2, 0x6041, 0, 0x1234, 2).data[0], 0x4B);
  EXPECT_EQ(encode_sdo_upload_response(2, 0x6061, 0, 9, 1).data[0], 0x4F);
  SdoResponse d;
  ASSERT_EQ(decode_sdo_response(r, d), DecodeError::ok);
  EXPECT_EQ(d.kind, SdoKind::upload);
  EXPECT_EQ(d.node, 2);
  EXPECT_EQ(d.index, 0x1000);
  EXPECT_EQ(d.size, 4);
  EXPECT_EQ(d.value, 0x00020192U);
}

TEST(Cia301Sdo, UploadResponseMasksUnusedBytes) {
  SdoResponse d;
  ASSERT_EQ(decode_sdo_response(frame(0x581, {0x4F, 0x61, 0x60, 0, 0x09, 0xEE, 0xEE, 0xEE}), d),
            DecodeError::ok);
  EXPECT_EQ(d.size, 1);
  EXPECT_EQ(d.value, 9U);
  // 0x42: expedited, size not indicated: all four bytes are taken.
  ASSERT_EQ(decode_sdo_response(frame(0x581, {0x42, 0x61, 0x60, 0, 1, 2, 3, 4}), d),
            DecodeError::ok);
  EXPECT_EQ(d.size, 0);
  EXPECT_EQ(d.value, 0x04030201U);
}

TEST(Cia301Sdo, AbortIsByteExactAndReadable) {
  const CanFrame a = encode_sdo_abort(3, 0x6060, 0, sdo_abort::kNoObject, true);
  EXPECT_EQ(a.id, 0x583U);
  EXPECT_EQ(bytes(a), (std::vector<std::uint8_t>{0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x02, 0x06}));
  SdoResponse d;
  ASSERT_EQ(decode_sdo_response(a, d), DecodeError::ok);
  EXPECT_EQ(d.kind, SdoKind::abort);
  EXPECT_EQ(d.abort_code, 0x06020000U);
  EXPECT_STREQ(sdo_abort_to_string(d.abort_code), "object does not exist in the object dictionary");
  EXPECT_STREQ(sdo_abort_to_string(0x06090030), "invalid value for parameter (download only)");
  EXPECT_STREQ(sdo_abort_to_string(0x05040000), "SDO protocol timed out");
  EXPECT_STREQ(sdo_abort_to_string(0x12345678), "unknown abort code");
  EXPECT_EQ(encode_sdo_abort(3, 0x6060, 0, sdo_abort::kTimeout, false).id, 0x603U);
}

TEST(Cia301Sdo, RequestDecoding) {
  SdoRequest r;
  ASSERT_EQ(decode_sdo_request(encode_sdo_download_request(7, 0x60FF, 0, 0xFFFFFC18, 4), r),
            DecodeError::ok);
  EXPECT_EQ(r.kind, SdoKind::download);
  EXPECT_EQ(r.node, 7);
  EXPECT_EQ(r.index, 0x60FF);
  EXPECT_EQ(r.size, 4);
  EXPECT_EQ(static_cast<std::int32_t>(r.value), -1000);
  ASSERT_EQ(decode_sdo_request(encode_sdo_upload_request(7, 0x6041, 0), r), DecodeError::ok);
  EXPECT_EQ(r.kind, SdoKind::upload);
  ASSERT_EQ(decode_sdo_request(frame(0x607, {0x2B, 0x40, 0x60, 0, 0x0F, 0, 0xAA, 0xAA}), r),
            DecodeError::ok);
  EXPECT_EQ(r.size, 2);
  EXPECT_EQ(r.value, 0x000FU);
}

TEST(Cia301Sdo, MalformedFramesAreReported) {
  SdoRequest q;
  SdoResponse p;
  EXPECT_EQ(decode_sdo_request(frame(0x601, {0x40, 0, 0x10, 0}), q), DecodeError::wrong_length);
  EXPECT_EQ(decode_sdo_request(frame(0x600, {0x40, 0, 0x10, 0, 0, 0, 0, 0}), q),
            DecodeError::wrong_cob_id);
  EXPECT_EQ(decode_sdo_request(frame(0x601, {0x21, 0, 0x10, 0, 8, 0, 0, 0}), q),
            DecodeError::unsupported);  // segmented download
  EXPECT_EQ(decode_sdo_request(frame(0x601, {0xE0, 0, 0x10, 0, 8, 0, 0, 0}), q),
            DecodeError::bad_command);
  EXPECT_EQ(decode_sdo_response(frame(0x581, {0x41, 0, 0x10, 0, 8, 0, 0, 0}), p),
            DecodeError::unsupported);  // segmented upload
  EXPECT_EQ(decode_sdo_response(frame(0x601, {0x60, 0, 0x10, 0, 0, 0, 0, 0}), p),
            DecodeError::wrong_cob_id);
  CanFrame ext = encode_sdo_download_response(1, 0x1000, 0);
  ext.id |= CanFrame::kEffFlag;
  EXPECT_EQ(decode_sdo_response(ext, p), DecodeError::bad_frame_type);
  CanFrame too_long = encode_sdo_download_response(1, 0x1000, 0);
  too_long.len = 9;
  EXPECT_EQ(decode_sdo_response(too_long, p), DecodeError::bad_frame_type);
}

TEST(Cia301Pdo, VelocityMappingRoundTrip) {
  const CanFrame r = encode_rpdo1(2, {0x000F, -1500});
  EXPECT_EQ(r.id, 0x202U);
  EXPECT_EQ(bytes(r), (std::vector<std::uint8_t>{0x0F, 0x00, 0x24, 0xFA, 0xFF, 0xFF}));
  std::uint8_t node = 0;
  VelocityRpdo rp;
  ASSERT_EQ(decode_rpdo1(r, node, rp), DecodeError::ok);
  EXPECT_EQ(node, 2);
  EXPECT_EQ(rp.target_velocity, -1500);
  VelocityTpdo1 t1;
  ASSERT_EQ(decode_tpdo1(encode_tpdo1(4, {0x0637, 123456}), node, t1), DecodeError::ok);
  EXPECT_EQ(node, 4);
  EXPECT_EQ(t1.statusword, 0x0637);
  EXPECT_EQ(t1.velocity_actual, 123456);
  VelocityTpdo2 t2;
  const CanFrame f2 = encode_tpdo2(4, {-7});
  EXPECT_EQ(f2.id, 0x284U);
  ASSERT_EQ(decode_tpdo2(f2, node, t2), DecodeError::ok);
  EXPECT_EQ(t2.position_actual, -7);
  EXPECT_EQ(decode_tpdo1(frame(0x184, {0x37, 0x06}), node, t1), DecodeError::wrong_length);
  EXPECT_EQ(decode_tpdo2(frame(0x184, {0, 0, 0, 0}), node, t2), DecodeError::wrong_cob_id);
}

TEST(Cia301Classify, KnownAndUnknownIds) {
  EXPECT_EQ(classify(frame(0x000, {1, 0})).kind, FrameKind::nmt);
  EXPECT_EQ(classify(frame(0x080, {})).kind, FrameKind::sync);
  const CobId e = classify(frame(0x083, {}));
  EXPECT_EQ(e.kind, FrameKind::emcy);
  EXPECT_EQ(e.node, 3);
  EXPECT_EQ(classify(frame(0x181, {})).kind, FrameKind::tpdo1);
  EXPECT_EQ(classify(frame(0x281, {})).kind, FrameKind::tpdo2);
  EXPECT_EQ(classify(frame(0x201, {})).kind, FrameKind::rpdo1);
  EXPECT_EQ(classify(frame(0x581, {})).kind, FrameKind::sdo_response);
  EXPECT_EQ(classify(frame(0x67F, {})).kind, FrameKind::sdo_request);
  EXPECT_EQ(classify(frame(0x77F, {})).kind, FrameKind::heartbeat);
  EXPECT_EQ(classify(frame(0x180, {})).kind, FrameKind::unknown);
  EXPECT_EQ(classify(frame(0x7E5, {})).kind, FrameKind::unknown);  // LSS
  EXPECT_EQ(classify(frame(0x181 | CanFrame::kEffFlag, {})).kind, FrameKind::unknown);
}

TEST(Cia301Robustness, EveryDecoderSurvivesArbitraryFrames) {
  // A cheap exhaustive-ish sweep: every 11-bit id x every length x a few payload patterns.
  std::uint64_t ok = 0;
  for (std::uint32_t id = 0; id < 0x800; ++id) {
    for (std::uint8_t len = 0; len <= 9; ++len) {
      CanFrame f;
      f.id = id;
      f.len = len;
      for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(id * 31U + i * 7U);
      NmtMessage n;
      Heartbeat h;
      Emcy e;
      SdoRequest q;
      SdoResponse p;
      std::uint8_t node = 0;
      VelocityRpdo r;
      VelocityTpdo1 t1;
      VelocityTpdo2 t2;
      ok += decode_nmt(f, n) == DecodeError::ok;
      ok += decode_sync(f) == DecodeError::ok;
      ok += decode_heartbeat(f, h) == DecodeError::ok;
      ok += decode_emcy(f, e) == DecodeError::ok;
      ok += decode_sdo_request(f, q) == DecodeError::ok;
      ok += decode_sdo_response(f, p) == DecodeError::ok;
      ok += decode_rpdo1(f, node, r) == DecodeError::ok;
      ok += decode_tpdo1(f, node, t1) == DecodeError::ok;
      ok += decode_tpdo2(f, node, t2) == DecodeError::ok;
      (void)classify(f);
    }
  }
  EXPECT_GT(ok, 0U);
}

}  // namespace
}  // namespace tandem::canopen
