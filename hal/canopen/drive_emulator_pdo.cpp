// The drive emulator's PDOs: communication (0x1400/0x1401, 0x1800/0x1801) and mapping
// (0x1600/0x1601, 0x1A00/0x1A01) parameters served by SDO, and the cyclic exchange by the
// configured mapping.
//
// SDO rules (CiA 301 7.4.8 and 7.5.2.35-37; where CiA 301 leaves the abort code open, the one
// chosen is named):
//   comm :00 (u8, read-only) = 2, the highest sub-index: no inhibit time / event timer.
//   comm :01 (u32) COB-ID. Bit 31 = not valid; bit 30 (RTR) is stored and ignored; bit 29
//        (29-bit id) -> 0x06090030; a valid COB-ID with CAN-id 0 -> 0x06090030; changing the
//        CAN-id while the PDO is valid (old and new value valid) -> 0x06090030.
//   comm :02 (u8) transmission type: RPDO 0..240 (applied at the next SYNC), 254, 255 (applied
//        on receipt); TPDO 1..240 (sent on every n-th SYNC). Others -> 0x06090030 (TPDO 0,
//        252..255: acyclic / RTR / event TPDOs are not implemented).
//   map :00 (u8) number of entries: only while the PDO is not valid, else 0x08000022; > 8 ->
//        0x06040042; n > 0 checks entries 1..n: an empty or unmappable one -> 0x06040041, more
//        than 64 bits -> 0x06040042.
//   map :01..:08 (u32) entry index << 16 | sub << 8 | bits: only while the PDO is not valid and
//        :00 = 0, else 0x08000022; 0 clears the entry; an object that does not exist, cannot be
//        mapped in that direction or has another size than `bits` -> 0x06040041.
//   other sub-indices -> 0x06090011; a size other than the object's -> 0x06070012 / 0x06070013.
// Mappable (sub 0, exact size): RPDO 0x6040 (16) and, velocity drive, 0x60FF (32) / joint
// drive, 0x6071 (16), 0x607A (32); TPDO 0x6041 (16), 0x6061 (8), 0x6064 (32), 0x606C (32) and,
// joint drive, 0x6077 (16). No dummy entries.
#include "hal/canopen/drive_emulator.hpp"

namespace tandem::canopen {
namespace {

struct PdoRef {
  PdoDirection direction = PdoDirection::rpdo;
  int slot = 0;
  bool mapping = false;  // 0x16xx / 0x1Axx
};

bool pdo_ref(std::uint16_t index, PdoRef& out) {
  const std::uint16_t bases[4] = {0x1400, 0x1600, 0x1800, 0x1A00};
  for (int b = 0; b < 4; ++b) {
    if (index >= bases[b] && index < bases[b] + kEmulatorPdos) {
      out.direction = b < 2 ? PdoDirection::rpdo : PdoDirection::tpdo;
      out.mapping = b % 2 == 1;
      out.slot = index - bases[b];
      return true;
    }
  }
  return false;
}

std::uint32_t size_abort(std::uint8_t size, std::uint8_t want) {
  if (size != 0 && size > want) return sdo_abort::kLengthTooHigh;
  if (size != 0 && size < want) return sdo_abort::kLengthTooLow;
  return 0;
}

PdoConfig default_pdo(PdoDirection d, int slot, std::uint8_t node, bool bare, bool joint) {
  if (bare) {
    const PdoEntry cw[] = {{0x6040, 0, 16}};
    const PdoEntry sw[] = {{0x6041, 0, 16}};
    const auto n = static_cast<std::uint8_t>(slot + 1);
    const std::uint32_t base = d == PdoDirection::rpdo ? (slot == 0 ? kCobRpdo1 : kCobRpdo2)
                                                       : (slot == 0 ? kCobTpdo1 : kCobTpdo2);
    if (slot != 0) return make_pdo(d, n, kPdoCobInvalid | (base + node), kPdoSyncEvery, nullptr, 0);
    return make_pdo(d, n, base + node, kPdoSyncEvery, d == PdoDirection::rpdo ? cw : sw, 1);
  }
  if (joint) {  // joint_drive.hpp's torque mapping
    const PdoEntry r1[] = {{0x6040, 0, 16}, {0x6071, 0, 16}};
    const PdoEntry t1[] = {{0x6041, 0, 16}, {0x6064, 0, 32}};
    const PdoEntry t2[] = {{0x606C, 0, 32}, {0x6077, 0, 16}};
    if (d == PdoDirection::rpdo) {
      return slot == 0 ? make_pdo(d, 1, kCobRpdo1 + node, kPdoSyncEvery, r1, 2)
                       : make_pdo(d, 2, kPdoCobInvalid | (kCobRpdo2 + node), kPdoEventProfile,
                                  nullptr, 0);
    }
    return slot == 0 ? make_pdo(d, 1, kCobTpdo1 + node, kPdoSyncEvery, t1, 2)
                     : make_pdo(d, 2, kCobTpdo2 + node, kPdoSyncEvery, t2, 2);
  }
  if (d == PdoDirection::rpdo) {
    if (slot == 0) {
      const PdoEntry e[] = {{0x6040, 0, 16}, {0x60FF, 0, 32}};
      return make_pdo(d, 1, kCobRpdo1 + node, kPdoSyncEvery, e, 2);
    }
    return make_pdo(d, 2, kPdoCobInvalid | (kCobRpdo2 + node), kPdoEventProfile, nullptr, 0);
  }
  if (slot == 0) {
    const PdoEntry e[] = {{0x6041, 0, 16}, {0x606C, 0, 32}};
    return make_pdo(d, 1, kCobTpdo1 + node, kPdoSyncEvery, e, 2);
  }
  const PdoEntry e[] = {{0x6064, 0, 32}};
  return make_pdo(d, 2, kCobTpdo2 + node, kPdoSyncEvery, e, 1);
}

}  // namespace

void DriveEmulator::reset_pdos() {
  for (int i = 0; i < kEmulatorPdos; ++i) {
    rpdo_[static_cast<std::size_t>(i)] = PdoSlot{};
    rpdo_[static_cast<std::size_t>(i)].config =
        default_pdo(PdoDirection::rpdo, i, node_, params_.bare_default_mapping,
                    params_.kind == DriveKind::joint);
    tpdo_[static_cast<std::size_t>(i)] = PdoSlot{};
    tpdo_[static_cast<std::size_t>(i)].config =
        default_pdo(PdoDirection::tpdo, i, node_, params_.bare_default_mapping,
                    params_.kind == DriveKind::joint);
  }
}

void DriveEmulator::clear_pending_rpdos() {
  for (PdoSlot& s : rpdo_) s.pending = false;
}

bool DriveEmulator::pdo_object(std::uint16_t index) const {
  PdoRef r;
  return pdo_ref(index, r);
}

std::uint8_t DriveEmulator::mappable_bits(PdoDirection d, std::uint16_t index,
                                          std::uint8_t sub) const {
  if (sub != 0) return 0;
  const bool joint = params_.kind == DriveKind::joint;
  if (d == PdoDirection::rpdo) {
    switch (index) {
      case 0x6040:
        return 16;
      case 0x60FF:
        return joint ? 0 : 32;
      case 0x6071:
        return joint ? 16 : 0;
      case 0x607A:
        return joint ? 32 : 0;
      default:
        return 0;
    }
  }
  if (index == 0x6077) return joint ? 16 : 0;
  switch (index) {
    case 0x6041:
      return 16;
    case 0x6061:
      return 8;
    case 0x6064:
    case 0x606C:
      return 32;
    default:
      return 0;
  }
}

std::uint32_t DriveEmulator::mapped_value(std::uint16_t index) const {
  switch (index) {
    case 0x6041:
      return static_cast<std::uint16_t>(statusword() ^ sw_xor_);
    case 0x6061:
      return static_cast<std::uint8_t>(mode_);
    case 0x6064:
      return static_cast<std::uint32_t>(position_units());
    case 0x606C:
      return static_cast<std::uint32_t>(velocity_units());
    case 0x6077:
      return static_cast<std::uint16_t>(torque_actual_);
    default:
      return 0;
  }
}

std::uint32_t DriveEmulator::pdo_sdo_read(std::uint16_t index, std::uint8_t sub,
                                          std::uint32_t& value, std::uint8_t& size) const {
  PdoRef r;
  pdo_ref(index, r);
  const PdoSlot& s =
      (r.direction == PdoDirection::rpdo ? rpdo_ : tpdo_)[static_cast<std::size_t>(r.slot)];
  if (!r.mapping) {
    switch (sub) {
      case 0:
        value = 2;
        size = 1;
        return 0;
      case 1:
        value = s.config.cob_id;
        size = 4;
        return 0;
      case 2:
        value = s.config.transmission_type;
        size = 1;
        return 0;
      default:
        return sdo_abort::kNoSubindex;
    }
  }
  if (sub == 0) {
    value = s.config.count;
    size = 1;
    return 0;
  }
  if (sub > kMaxPdoEntries) return sdo_abort::kNoSubindex;
  value = encode_mapping(s.config.entries[static_cast<std::size_t>(sub - 1)]);
  size = 4;
  return 0;
}

std::uint32_t DriveEmulator::pdo_sdo_write(std::uint16_t index, std::uint8_t sub,
                                           std::uint32_t value, std::uint8_t size) {
  PdoRef r;
  pdo_ref(index, r);
  PdoSlot& s =
      (r.direction == PdoDirection::rpdo ? rpdo_ : tpdo_)[static_cast<std::size_t>(r.slot)];
  PdoConfig& c = s.config;
  if (!r.mapping) {
    if (sub == 0) return sdo_abort::kReadOnly;
    if (sub > 2) return sdo_abort::kNoSubindex;
    if (const std::uint32_t a = size_abort(size, sub == 1 ? 4 : 1)) return a;
    if (sub == 1) {
      const bool now_valid = (value & kPdoCobInvalid) == 0;
      if ((value & kPdoCobExtended) != 0) return sdo_abort::kInvalidValue;
      if (now_valid && (value & kPdoCobIdMask) == 0) return sdo_abort::kInvalidValue;
      if (c.valid() && now_valid && (value & kPdoCobIdMask) != c.can_id())
        return sdo_abort::kInvalidValue;
      if (now_valid && !c.valid()) s.sync_count = 0;  // a new PDO counts SYNCs from here
      c.cob_id = value;
      s.pending = false;
      return 0;
    }
    const auto type = static_cast<std::uint8_t>(value);
    const bool ok = r.direction == PdoDirection::rpdo
                        ? transmission_type_allowed(PdoDirection::rpdo, type)
                        : type >= kPdoSyncEvery && type <= kPdoSyncMax;
    if (!ok || value > 0xFF) return sdo_abort::kInvalidValue;
    c.transmission_type = type;
    s.sync_count = 0;
    return 0;
  }
  if (sub > kMaxPdoEntries) return sdo_abort::kNoSubindex;
  if (const std::uint32_t a = size_abort(size, sub == 0 ? 1 : 4)) return a;
  // CiA 301's procedure: destroy the PDO (COB-ID bit 31), disable the mapping (:00 = 0), write
  // the entries, enable (:00 = n), create the PDO. A step out of order is refused.
  if (c.valid()) return sdo_abort::kDeviceState;
  if (sub == 0) {
    if (value > static_cast<std::uint32_t>(kMaxPdoEntries)) return sdo_abort::kPdoLength;
    int bits = 0;
    for (std::uint32_t i = 0; i < value; ++i) {
      const PdoEntry& e = c.entries[i];
      if (e.bits == 0 || mappable_bits(r.direction, e.index, e.sub) != e.bits)
        return sdo_abort::kCannotMap;
      bits += e.bits;
    }
    if (bits > kMaxPdoBits) return sdo_abort::kPdoLength;
    c.count = static_cast<std::uint8_t>(value);
    return 0;
  }
  if (c.count != 0) return sdo_abort::kDeviceState;
  const PdoEntry e = decode_mapping(value);
  if (value != 0 && (e.bits == 0 || mappable_bits(r.direction, e.index, e.sub) != e.bits))
    return sdo_abort::kCannotMap;
  c.entries[static_cast<std::size_t>(sub - 1)] = e;
  return 0;
}

bool DriveEmulator::receive_rpdo(const hal::CanFrame& f) {
  if ((f.id & (hal::CanFrame::kEffFlag | hal::CanFrame::kRtrFlag | hal::CanFrame::kErrFlag)) != 0)
    return false;
  for (int i = 0; i < kEmulatorPdos; ++i) {
    PdoSlot& s = rpdo_[static_cast<std::size_t>(i)];
    if (!s.config.valid() || s.config.can_id() != f.id) continue;
    if (f.len != s.config.bytes()) {
      ++counters_.malformed;  // made with another mapping: none of it is trusted
      return true;
    }
    ++counters_.rpdos;
    s.len = f.len;
    for (int b = 0; b < f.len; ++b) s.data[b] = f.data[b];
    if (s.config.transmission_type <= kPdoSyncMax) {
      s.pending = true;  // applied at the next SYNC
      return true;
    }
    std::uint16_t c = 0;
    apply_rpdo_values(i, &c);
    if (find_entry(s.config, 0x6040) >= 0) apply_controlword(c);
    return true;
  }
  return false;
}

void DriveEmulator::apply_rpdo_values(int i, std::uint16_t* controlword) {
  const PdoSlot& s = rpdo_[static_cast<std::size_t>(i)];
  std::uint32_t v[kMaxPdoEntries] = {};
  if (!unpack_pdo(s.config, s.data, s.len, v)) return;
  for (int k = 0; k < s.config.count; ++k) {
    switch (s.config.entries[static_cast<std::size_t>(k)].index) {
      case 0x6040:
        *controlword = static_cast<std::uint16_t>(v[k]);
        break;
      case 0x60FF:
        target_units_ = static_cast<std::int32_t>(v[k]);
        break;
      case 0x6071:
        target_torque_ = static_cast<std::int16_t>(sign_extend(v[k], 16));
        break;
      case 0x607A:
        target_position_ = static_cast<std::int32_t>(v[k]);
        break;
      default:
        break;
    }
  }
}

void DriveEmulator::send_tpdos() {
  for (PdoSlot& s : tpdo_) {
    if (!s.config.valid()) continue;
    if (++s.sync_count < s.config.transmission_type) continue;
    s.sync_count = 0;
    std::uint32_t v[kMaxPdoEntries] = {};
    for (int k = 0; k < s.config.count; ++k)
      v[k] = mapped_value(s.config.entries[static_cast<std::size_t>(k)].index);
    std::uint8_t d[8] = {};
    const std::uint8_t len = pack_pdo(s.config, v, d);
    send(encode_pdo(s.config.can_id(), d, len));
  }
}

}  // namespace tandem::canopen
