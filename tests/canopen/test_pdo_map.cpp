// PDO descriptions: the mapping-entry encoding, the checks, and pack/unpack of payloads.
#include <gtest/gtest.h>

#include <vector>

#include "hal/canopen/cia301.hpp"
#include "hal/canopen/pdo_map.hpp"

namespace tandem::canopen {
namespace {

TEST(PdoMap, MappingEntryEncodingIsIndexSubBits) {
  EXPECT_EQ(encode_mapping({0x6040, 0, 16}), 0x60400010U);
  EXPECT_EQ(encode_mapping({0x2001, 0x03, 8}), 0x20010308U);
  const PdoEntry e = decode_mapping(0x607A0020U);
  EXPECT_EQ(e.index, 0x607A);
  EXPECT_EQ(e.sub, 0);
  EXPECT_EQ(e.bits, 32);
  EXPECT_EQ(decode_mapping(encode_mapping({0x1A2B, 0xC3, 0x07})), (PdoEntry{0x1A2B, 0xC3, 7}));
}

TEST(PdoMap, ObjectIndicesFollowTheDirectionAndNumber) {
  PdoConfig p = make_pdo(PdoDirection::rpdo, 2, 0x301, 1, nullptr, 0);
  EXPECT_EQ(p.communication_index(), 0x1401);
  EXPECT_EQ(p.mapping_index(), 0x1601);
  p = make_pdo(PdoDirection::tpdo, 1, 0x181, 1, nullptr, 0);
  EXPECT_EQ(p.communication_index(), 0x1800);
  EXPECT_EQ(p.mapping_index(), 0x1A00);
}

TEST(PdoMap, ValidationRules) {
  const PdoEntry four32[] = {{0x6064, 0, 32}, {0x606C, 0, 32}, {0x6041, 0, 16}};
  PdoConfig p = make_pdo(PdoDirection::tpdo, 1, 0x181, 1, four32, 2);
  EXPECT_EQ(validate(p), PdoMapError::ok);
  EXPECT_EQ(p.total_bits(), 64);
  EXPECT_EQ(p.bytes(), 8);
  p = make_pdo(PdoDirection::tpdo, 1, 0x181, 1, four32, 3);
  EXPECT_EQ(validate(p), PdoMapError::too_long);
  p = make_pdo(PdoDirection::tpdo, 1, 0x181, 1, four32, 2);
  p.count = 9;
  EXPECT_EQ(validate(p), PdoMapError::too_many_entries);
  const PdoEntry zero[] = {{0x6041, 0, 0}};
  EXPECT_EQ(validate(make_pdo(PdoDirection::tpdo, 1, 0x181, 1, zero, 1)), PdoMapError::empty_entry);
  EXPECT_EQ(validate(make_pdo(PdoDirection::tpdo, 1, 0x20000181, 1, four32, 1)),
            PdoMapError::bad_cob_id);
  EXPECT_EQ(validate(make_pdo(PdoDirection::tpdo, 1, 0, 1, four32, 1)), PdoMapError::bad_cob_id);
  // Not valid (bit 31): the CAN-id does not matter.
  EXPECT_EQ(validate(make_pdo(PdoDirection::tpdo, 1, kPdoCobInvalid, 1, four32, 1)),
            PdoMapError::ok);
  EXPECT_EQ(validate(make_pdo(PdoDirection::rpdo, 1, 0x201, 241, four32, 1)),
            PdoMapError::bad_transmission);
  EXPECT_EQ(validate(make_pdo(PdoDirection::rpdo, 1, 0x201, 255, four32, 1)), PdoMapError::ok);
  EXPECT_EQ(validate(make_pdo(PdoDirection::rpdo, 0, 0x201, 1, four32, 1)),
            PdoMapError::bad_number);
}

TEST(PdoMap, PackMatchesTheFixedVelocityEncodersByteForByte) {
  const PdoEntry e[] = {{0x6040, 0, 16}, {0x60FF, 0, 32}};
  const PdoConfig p = make_pdo(PdoDirection::rpdo, 1, 0x203, 1, e, 2);
  const std::uint32_t v[] = {0x000F, static_cast<std::uint32_t>(-123456)};
  std::uint8_t d[8] = {};
  ASSERT_EQ(pack_pdo(p, v, d), 6);
  const hal::CanFrame ref = encode_rpdo1(3, {0x000F, -123456});
  EXPECT_EQ(std::vector<std::uint8_t>(d, d + 6), std::vector<std::uint8_t>(ref.data, ref.data + 6));
}

TEST(PdoMap, RoundTripWithBitFieldsAndSignedValues) {
  // 1 + 7 + 16 + 8 + 32 = 64 bits: entries that straddle bytes.
  const PdoEntry e[] = {
      {0x2000, 1, 1}, {0x2000, 2, 7}, {0x6071, 0, 16}, {0x2000, 3, 8}, {0x607A, 0, 32}};
  const PdoConfig p = make_pdo(PdoDirection::rpdo, 1, 0x201, 1, e, 5);
  ASSERT_EQ(validate(p), PdoMapError::ok);
  const std::uint32_t in[] = {1, 0x55, static_cast<std::uint16_t>(-300), 0xA5,
                              static_cast<std::uint32_t>(-7654321)};
  std::uint8_t d[8] = {};
  ASSERT_EQ(pack_pdo(p, in, d), 8);
  EXPECT_EQ(d[0], 0xAB);  // bit 0 = 1, bits 1..7 = 0x55
  std::uint32_t out[kMaxPdoEntries] = {};
  ASSERT_TRUE(unpack_pdo(p, d, 8, out));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(out[i], in[i]) << i;
  EXPECT_EQ(sign_extend(out[2], 16), -300);
  EXPECT_EQ(sign_extend(out[4], 32), -7654321);
  EXPECT_EQ(sign_extend(0x7F, 8), 127);
  EXPECT_EQ(sign_extend(0x80, 8), -128);
  // Values wider than their entry lose the high bits, never spill into the next entry.
  const std::uint32_t wide[] = {3, 0xFF, 0, 0, 0};
  ASSERT_EQ(pack_pdo(p, wide, d), 8);
  ASSERT_TRUE(unpack_pdo(p, d, 8, out));
  EXPECT_EQ(out[0], 1U);
  EXPECT_EQ(out[1], 0x7FU);
  EXPECT_EQ(out[2], 0U);
}

TEST(PdoMap, UnpackRefusesAnotherLength) {
  const PdoEntry e[] = {{0x6041, 0, 16}, {0x6064, 0, 32}};
  const PdoConfig p = make_pdo(PdoDirection::tpdo, 1, 0x181, 1, e, 2);
  const std::uint8_t d[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  std::uint32_t out[kMaxPdoEntries] = {99, 99};
  EXPECT_FALSE(unpack_pdo(p, d, 5, out));
  EXPECT_FALSE(unpack_pdo(p, d, 7, out));
  EXPECT_EQ(out[0], 99U);
  ASSERT_TRUE(unpack_pdo(p, d, 6, out));
  EXPECT_EQ(out[0], 0x0201U);
  EXPECT_EQ(out[1], 0x06050403U);
  EXPECT_EQ(find_entry(p, 0x6064), 1);
  EXPECT_EQ(find_entry(p, 0x606C), -1);
}

}  // namespace
}  // namespace tandem::canopen
