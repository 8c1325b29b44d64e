#pragma once
// PDO descriptions (CiA 301 7.4.8, objects 0x1400/0x1600 for RPDOs, 0x1800/0x1A00 for TPDOs):
// which PDO, its COB-ID, its transmission type and the objects mapped into its payload, with
// the mapping-entry encoding, the checks a mapping must pass and a generic pack/unpack of a
// frame payload from/to the mapped values. Used by the master (what it configures by SDO and
// how it encodes/decodes the cyclic frames) and by the drive emulator (what it was configured
// with). Plain data, no allocation, so it may run in the loop.
#include <array>
#include <cstdint>

namespace tandem::canopen {

inline constexpr int kMaxPdoEntries = 8;  // sub-indices 1..8 of the mapping record
inline constexpr int kMaxPdoBits = 64;    // one classic CAN frame
// COB-ID bit 31: the PDO does not exist ("not valid"); bit 30: no RTR allowed (TPDO); bit 29:
// 29-bit CAN identifier (not supported here: an 11-bit id only).
inline constexpr std::uint32_t kPdoCobInvalid = 0x80000000U;
inline constexpr std::uint32_t kPdoCobNoRtr = 0x40000000U;
inline constexpr std::uint32_t kPdoCobExtended = 0x20000000U;
inline constexpr std::uint32_t kPdoCobIdMask = 0x7FFU;

// Transmission types (sub-index 2): 0 synchronous acyclic, 1..240 synchronous (a TPDO goes out
// on every n-th SYNC, an RPDO is applied at the next SYNC), 254/255 event-driven (an RPDO is
// applied on receipt). 241..251 are reserved, 252/253 RTR-only.
inline constexpr std::uint8_t kPdoSyncEvery = 1;
inline constexpr std::uint8_t kPdoSyncMax = 240;
inline constexpr std::uint8_t kPdoEventManufacturer = 254;
inline constexpr std::uint8_t kPdoEventProfile = 255;

enum class PdoDirection : std::uint8_t { rpdo, tpdo };

// One mapping entry: object index, sub-index and length in bits, encoded as one UNSIGNED32
// index << 16 | sub << 8 | bits.
struct PdoEntry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;
  friend constexpr bool operator==(const PdoEntry& a, const PdoEntry& b) {
    return a.index == b.index && a.sub == b.sub && a.bits == b.bits;
  }
};
constexpr std::uint32_t encode_mapping(const PdoEntry& e) {
  return (static_cast<std::uint32_t>(e.index) << 16) | (static_cast<std::uint32_t>(e.sub) << 8) |
         e.bits;
}
constexpr PdoEntry decode_mapping(std::uint32_t v) {
  return {static_cast<std::uint16_t>(v >> 16), static_cast<std::uint8_t>((v >> 8) & 0xFF),
          static_cast<std::uint8_t>(v & 0xFF)};
}

struct PdoConfig {
  PdoDirection direction = PdoDirection::rpdo;
  std::uint8_t number = 1;  // 1-based: RPDO1 -> 0x1400 / 0x1600, TPDO2 -> 0x1801 / 0x1A01
  std::uint32_t cob_id = kPdoCobInvalid;  // as in sub-index 1, bit 31 included
  std::uint8_t transmission_type = kPdoSyncEvery;
  std::uint8_t count = 0;  // mapping sub-index 0: entries in use
  std::array<PdoEntry, kMaxPdoEntries> entries{};

  bool valid() const { return (cob_id & kPdoCobInvalid) == 0; }
  std::uint32_t can_id() const { return cob_id & kPdoCobIdMask; }
  std::uint16_t communication_index() const {
    return static_cast<std::uint16_t>((direction == PdoDirection::rpdo ? 0x1400 : 0x1800) + number -
                                      1);
  }
  std::uint16_t mapping_index() const {
    return static_cast<std::uint16_t>(communication_index() + 0x200);
  }
  int total_bits() const;
  // Payload bytes the mapping fills (bits rounded up to whole bytes).
  std::uint8_t bytes() const { return static_cast<std::uint8_t>((total_bits() + 7) / 8); }
};

// Builds a PDO from a list (at most kMaxPdoEntries are taken; validate() reports the rest).
PdoConfig make_pdo(PdoDirection direction, std::uint8_t number, std::uint32_t cob_id,
                   std::uint8_t transmission_type, const PdoEntry* entries, int count);

enum class PdoMapError : std::uint8_t {
  ok,
  bad_number,        // PDO number 0
  too_many_entries,  // count > 8
  too_long,          // more than 64 bits mapped
  empty_entry,       // an entry of 0 bits, or index 0
  bad_cob_id,        // a 29-bit id, or a CAN-id of 0 (NMT) on a valid PDO
  bad_transmission,  // a transmission type outside what the direction allows
};
const char* to_string(PdoMapError e);
// The checks every PDO must pass whoever made it (master, emulator, a test).
PdoMapError validate(const PdoConfig& p);
// Whether `type` is a transmission type of that direction (CiA 301: RPDO 0..240, 254, 255;
// TPDO also 252/253, RTR-only, which nobody here implements and so is refused).
bool transmission_type_allowed(PdoDirection direction, std::uint8_t type);

// values[i] is the value of entries[i], its low `bits` bits used (two's complement for signed
// objects). Bits are laid out little-endian, entry 1 first (CiA 301 7.4.8.1). Writes bytes()
// bytes to out (at most 8) and returns that count.
std::uint8_t pack_pdo(const PdoConfig& p, const std::uint32_t* values, std::uint8_t* out);
// The inverse: values[i] receives entry i zero-extended. False (values untouched) when `len` is
// not exactly bytes(): a frame of another length was made with another mapping.
bool unpack_pdo(const PdoConfig& p, const std::uint8_t* data, std::uint8_t len,
                std::uint32_t* values);
// A value of `bits` bits (1..32) as a signed number (for INTEGER8/16/32 objects).
constexpr std::int32_t sign_extend(std::uint32_t v, int bits) {
  if (bits <= 0) return 0;
  if (bits >= 32) return static_cast<std::int32_t>(v);
  const std::uint32_t m = 1U << (bits - 1);
  v &= (m << 1) - 1U;
  return static_cast<std::int32_t>((v ^ m)) - static_cast<std::int32_t>(m);
}

// Position of the entry mapping `index`:`sub` in p, or -1.
int find_entry(const PdoConfig& p, std::uint16_t index, std::uint8_t sub = 0);

}  // namespace tandem::canopen
