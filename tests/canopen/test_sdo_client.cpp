#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "fake_bus.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "hal/canopen/sdo_client.hpp"

namespace tandem::canopen {
namespace {

using testing::FakeBus;
using testing::ManualClock;
constexpr std::int64_t kMs = 1'000'000;

struct Sink final : FrameSink {
  std::vector<hal::CanFrame> frames;
  void on_frame(const hal::CanFrame& f) override { frames.push_back(f); }
};

// Client and one emulated drive; the drive runs whenever the client sleeps.
struct Rig {
  FakeBus client_bus;
  FakeBus drive_bus;
  ManualClock clock;
  DriveEmulator drive{5, drive_bus, {}};
  SdoClient client{client_bus, clock, 50 * kMs};
  Sink sink;
  Rig() {
    client_bus.peer = &drive_bus;
    drive_bus.peer = &client_bus;
    clock.on_sleep = [this](std::int64_t now) {
      hal::CanFrame f;
      while (drive_bus.receive(f)) drive.on_frame(f, now);
      drive.advance_to(now);
    };
    client.set_sink(&sink);
    drive.advance_to(0);
    clock.sleep_until_ns(5 * kMs);  // boot-up is in the client's inbox now
  }
};

TEST(SdoClient, UploadAndDownloadAgainstTheEmulator) {
  Rig r;
  std::uint32_t v = 0;
  ASSERT_TRUE(r.client.upload(5, 0x1000, 0, v, 4).ok());
  EXPECT_EQ(v, kDeviceTypeVelocityDrive);
  ASSERT_EQ(r.sink.frames.size(), 1U);  // the boot-up went to the sink, not lost
  EXPECT_EQ(r.sink.frames[0].id, 0x705U);
  EXPECT_TRUE(r.client.download(5, 0x6060, 0, 3, 1).ok());
  EXPECT_EQ(r.drive.mode_of_operation(), 3);
  EXPECT_TRUE(r.client.download(5, 0x60FF, 0, static_cast<std::uint32_t>(-1234), 4).ok());
  ASSERT_TRUE(r.client.upload(5, 0x60FF, 0, v, 4).ok());
  EXPECT_EQ(static_cast<std::int32_t>(v), -1234);
  EXPECT_LE(r.clock.now, 5 * kMs + 5 * kMs);  // one poll step per transfer
}

TEST(SdoClient, AbortIsReportedWithReadableText) {
  Rig r;
  const SdoResult res = r.client.download(5, 0x6060, 0, 5, 1);
  EXPECT_EQ(res.error, SdoError::aborted);
  EXPECT_EQ(res.abort_code, sdo_abort::kInvalidValue);
  EXPECT_STREQ(res.detail(), "invalid value for parameter (download only)");
  std::uint32_t v = 0;
  EXPECT_EQ(r.client.upload(5, 0x2222, 0, v).abort_code, sdo_abort::kNoObject);
}

TEST(SdoClient, TimeoutIsMeasuredOnTheClockAndAbortsTheTransfer) {
  Rig r;
  r.drive.kill();
  const std::int64_t t0 = r.clock.now;
  std::uint32_t v = 0;
  const SdoResult res = r.client.upload(5, 0x1000, 0, v);
  EXPECT_EQ(res.error, SdoError::timeout);
  EXPECT_EQ(r.clock.now - t0, 50 * kMs);
  EXPECT_EQ(r.client.timeouts(), 1U);
  const hal::CanFrame& last = r.client_bus.sent.back();
  EXPECT_EQ(last.id, 0x605U);
  EXPECT_EQ(last.data[0], 0x80);
  EXPECT_EQ(get_u32(&last.data[4]), sdo_abort::kTimeout);
}

// With retries, each attempt times out on the clock and aborts; a drive that answers the
// second attempt is a success (seen on CI: a TCG guest stalled the drive process > 50 ms).
TEST(SdoClient, RetriesAfterATimeout) {
  Rig r;
  r.client.set_retries(2);
  r.drive.kill();
  const std::int64_t t0 = r.clock.now;
  std::uint32_t v = 0;
  EXPECT_EQ(r.client.upload(5, 0x1000, 0, v).error, SdoError::timeout);
  EXPECT_EQ(r.clock.now - t0, 3 * 50 * kMs);
  EXPECT_EQ(r.client.timeouts(), 3U);
  EXPECT_EQ(r.client.transfers(), 1U);

  Rig late;
  late.client.set_retries(1);
  int sleeps = 0;
  late.drive.kill();
  late.clock.on_sleep = [&late, &sleeps](std::int64_t now) {
    // The drive comes back during the first attempt's wait, too late for it.
    if (++sleeps == 40) late.drive.power_cycle(now);
    hal::CanFrame f;
    while (late.drive_bus.receive(f)) late.drive.on_frame(f, now);
    late.drive.advance_to(now);
  };
  EXPECT_TRUE(late.client.upload(5, 0x1000, 0, v, 4).ok());
  EXPECT_EQ(v, kDeviceTypeVelocityDrive);
  EXPECT_EQ(late.client.timeouts(), 1U);
}

TEST(SdoClient, UnexpectedSizeAndRefusedSend) {
  Rig r;
  std::uint32_t v = 0;
  EXPECT_EQ(r.client.upload(5, 0x6041, 0, v, 4).error, SdoError::wrong_size);  // u16 object
  r.client_bus.refuse = true;
  EXPECT_EQ(r.client.upload(5, 0x6041, 0, v).error, SdoError::send_failed);
}

TEST(SdoClient, LateAnswerForAnotherObjectIsSkipped) {
  Rig r;
  // A stale response to an earlier transfer sits in the inbox before the real one.
  r.client_bus.inbox.push_back(encode_sdo_upload_response(5, 0x1017, 0, 7, 2));
  std::uint32_t v = 0;
  ASSERT_TRUE(r.client.upload(5, 0x1000, 0, v, 4).ok());
  EXPECT_EQ(v, kDeviceTypeVelocityDrive);
  EXPECT_EQ(r.client.stale_responses(), 1U);
}

TEST(SdoClient, LateAcknowledgementOfTheSameObjectIsSkipped) {
  Rig r;
  // A retried download of 0x6007 was acknowledged twice; the second ack arrives while the
  // read-back upload of the same object waits for its answer.
  r.client_bus.inbox.push_back(encode_sdo_download_response(5, 0x6007, 0));
  std::uint32_t v = 0;
  ASSERT_TRUE(r.client.upload(5, 0x6007, 0, v, 2).ok());
  EXPECT_EQ(v, 1U);  // the profile's default: fault signal
  EXPECT_EQ(r.client.stale_responses(), 1U);
}

}  // namespace
}  // namespace tandem::canopen
