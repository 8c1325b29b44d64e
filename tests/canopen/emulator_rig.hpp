#pragma once
// Shared by the canopen tests: one DriveEmulator (node 1) on a FakeBus, booted to
// pre-operational, with expedited SDO helpers; each test file derives its own Rig from it and
// adds what only that file needs (cycles, remapping, bring-up). Also the PDO comparison the
// master tests use to check what a drive was configured with.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <ios>

#include "fake_bus.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "hal/canopen/pdo_map.hpp"

namespace tandem::canopen::testing {

struct EmulatorRig {
  FakeBus bus;
  DriveEmulator drive;
  std::int64_t now = 0;

  explicit EmulatorRig(const DriveParams& p) : drive(1, bus, p) {
    drive.advance_to(0);
    drive.advance_to(p.boot_delay_ns);
    now = p.boot_delay_ns;
  }
  void feed(const hal::CanFrame& f) { drive.on_frame(f, now); }
  // One SDO request; the drive's single answer (an empty frame, and a failure, if it sent
  // none or several).
  hal::CanFrame sdo(const hal::CanFrame& req) {
    bus.take();
    feed(req);
    const auto out = bus.take();
    EXPECT_EQ(out.size(), 1U);
    return out.empty() ? hal::CanFrame{} : out.back();
  }
  // SDO download; the abort code, 0 when acknowledged.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                      std::uint8_t size) {
    const hal::CanFrame a = sdo(encode_sdo_download_request(1, index, sub, value, size));
    return a.data[0] == 0x60 ? 0U : get_u32(&a.data[4]);
  }
  // SDO upload; an abort is a failure naming the object.
  std::uint32_t read(std::uint16_t index, std::uint8_t sub = 0) {
    const hal::CanFrame a = sdo(encode_sdo_upload_request(1, index, sub));
    EXPECT_NE(a.data[0], 0x80) << "upload aborted " << std::hex << index << ":" << int{sub};
    return get_u32(&a.data[4]);
  }
};

inline bool same_pdo(const PdoConfig& a, const PdoConfig& b) {
  if (a.cob_id != b.cob_id || a.transmission_type != b.transmission_type || a.count != b.count)
    return false;
  for (int k = 0; k < a.count; ++k)
    if (!(a.entries[static_cast<std::size_t>(k)] == b.entries[static_cast<std::size_t>(k)]))
      return false;
  return true;
}

}  // namespace tandem::canopen::testing
