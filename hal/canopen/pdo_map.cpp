#include "hal/canopen/pdo_map.hpp"

namespace tandem::canopen {

int PdoConfig::total_bits() const {
  int bits = 0;
  const int n = count < kMaxPdoEntries ? count : kMaxPdoEntries;
  for (int i = 0; i < n; ++i) bits += entries[static_cast<std::size_t>(i)].bits;
  return bits;
}

PdoConfig make_pdo(PdoDirection direction, std::uint8_t number, std::uint32_t cob_id,
                   std::uint8_t transmission_type, const PdoEntry* entries, int count) {
  PdoConfig p;
  p.direction = direction;
  p.number = number;
  p.cob_id = cob_id;
  p.transmission_type = transmission_type;
  p.count = static_cast<std::uint8_t>(count < 0 ? 0 : count);
  for (int i = 0; i < count && i < kMaxPdoEntries; ++i)
    p.entries[static_cast<std::size_t>(i)] = entries[i];
  return p;
}

const char* to_string(PdoMapError e) {
  switch (e) {
    case PdoMapError::ok:
      return "ok";
    case PdoMapError::bad_number:
      return "PDO number: expected 1 or more";
    case PdoMapError::too_many_entries:
      return "mapping: expected at most 8 entries";
    case PdoMapError::too_long:
      return "mapping: expected at most 64 bits in all";
    case PdoMapError::empty_entry:
      return "mapping entry: expected an object index and a length of 1..64 bits";
    case PdoMapError::bad_cob_id:
      return "COB-ID: expected an 11-bit CAN-id other than 0";
    case PdoMapError::bad_transmission:
      return "transmission type: expected 0..240, 254 or 255";
  }
  return "?";
}

bool transmission_type_allowed(PdoDirection /*direction*/, std::uint8_t type) {
  return type <= kPdoSyncMax || type == kPdoEventManufacturer || type == kPdoEventProfile;
}

PdoMapError validate(const PdoConfig& p) {
  if (p.number < 1) return PdoMapError::bad_number;
  if (p.count > kMaxPdoEntries) return PdoMapError::too_many_entries;
  for (int i = 0; i < p.count; ++i) {
    const PdoEntry& e = p.entries[static_cast<std::size_t>(i)];
    if (e.index == 0 || e.bits == 0 || e.bits > kMaxPdoBits) return PdoMapError::empty_entry;
  }
  if (p.total_bits() > kMaxPdoBits) return PdoMapError::too_long;
  if ((p.cob_id & kPdoCobExtended) != 0) return PdoMapError::bad_cob_id;
  if (p.valid() && p.can_id() == 0) return PdoMapError::bad_cob_id;
  if (!transmission_type_allowed(p.direction, p.transmission_type))
    return PdoMapError::bad_transmission;
  return PdoMapError::ok;
}

std::uint8_t pack_pdo(const PdoConfig& p, const std::uint32_t* values, std::uint8_t* out) {
  const std::uint8_t len = p.bytes() > 8 ? 8 : p.bytes();
  for (int i = 0; i < len; ++i) out[i] = 0;
  int bit = 0;
  for (int i = 0; i < p.count && i < kMaxPdoEntries; ++i) {
    const int bits = p.entries[static_cast<std::size_t>(i)].bits;
    for (int b = 0; b < bits && bit < kMaxPdoBits; ++b, ++bit) {
      // Objects are at most 32 bits here; higher bits of a longer entry are zero.
      const bool one = b < 32 && ((values[i] >> b) & 1U) != 0;
      if (one) out[bit / 8] = static_cast<std::uint8_t>(out[bit / 8] | (1U << (bit % 8)));
    }
  }
  return len;
}

bool unpack_pdo(const PdoConfig& p, const std::uint8_t* data, std::uint8_t len,
                std::uint32_t* values) {
  if (p.total_bits() > kMaxPdoBits || len != p.bytes()) return false;
  int bit = 0;
  for (int i = 0; i < p.count && i < kMaxPdoEntries; ++i) {
    const int bits = p.entries[static_cast<std::size_t>(i)].bits;
    std::uint32_t v = 0;
    for (int b = 0; b < bits; ++b, ++bit) {
      if (b < 32 && ((data[bit / 8] >> (bit % 8)) & 1U) != 0) v |= 1U << b;
    }
    values[i] = v;
  }
  return true;
}

int find_entry(const PdoConfig& p, std::uint16_t index, std::uint8_t sub) {
  for (int i = 0; i < p.count && i < kMaxPdoEntries; ++i) {
    const PdoEntry& e = p.entries[static_cast<std::size_t>(i)];
    if (e.index == index && e.sub == sub) return i;
  }
  return -1;
}

}  // namespace tandem::canopen
