'use strict';
// Object dictionary of the JavaScript wheel drive (js_drives.js), built with the `canopen`
// package's Eds, every object with the data type CiA 301 / CiA 402 give it. The package's own
// helpers are not used for 0x1016, 0x1017 and the PDO records: setHeartbeatProducerTime() makes
// 0x1017 UNSIGNED32 (CiA 301: UNSIGNED16), and addReceivePdo()/addTransmitPdo() size a mapping
// record to its initial mapping, leaving no sub-indices to remap by SDO. Every value that must
// survive an NMT reset has a defaultValue (the package's reset restores top-level objects to
// it; records are restored by restoreRecords()).
//
// Also here: sdoDownloadCheck(), the checks of an expedited SDO download that CiA 301 asks of a
// server and the package (6.2.1) does not make: a length that does not match the object's type
// (the package would store it, or throw a RangeError and end the process), a value outside the
// object's range, and PDO mapping entries that name an object that cannot be mapped or overflow
// 8 bytes. The caller answers with the abort code returned instead of passing the request on.
const { Eds, DataType, ObjectType, AccessType } = require('canopen');
const { kSupportedModes } = require('./cia402');

const RW = AccessType.READ_WRITE;
const RO = AccessType.READ_ONLY;
const CONST = AccessType.CONSTANT;

// CiA 301 table 22 abort codes used here.
const Abort = Object.freeze({
  UNSUPPORTED_ACCESS: 0x06010000,
  CANNOT_MAP: 0x06040041,
  PDO_LENGTH: 0x06040042,
  LENGTH_MISMATCH: 0x06070010,
  LENGTH_TOO_HIGH: 0x06070012,
  LENGTH_TOO_LOW: 0x06070013,
  VALUE_INVALID: 0x06090030,
  VALUE_HIGH: 0x06090031,
  VALUE_LOW: 0x06090032,
});

const kDeviceType = 0x00020192;  // CiA 402 (0x0192), servo drive (bit 17)
const kSizeOf = {
  [DataType.INTEGER8]: 1, [DataType.UNSIGNED8]: 1, [DataType.INTEGER16]: 2,
  [DataType.UNSIGNED16]: 2, [DataType.INTEGER32]: 4, [DataType.UNSIGNED32]: 4,
};

function v(eds, index, name, dataType, accessType, defaultValue, extra = {}) {
  return eds.addEntry(index, { parameterName: name, objectType: ObjectType.VAR, dataType,
    accessType, defaultValue, ...extra });
}

// An ARRAY / RECORD with sub-entries [sub, name, dataType, access, default, extra]; sub 0 holds
// `highest` (or the highest sub given) and is restored on reset like the others.
function rec(eds, index, name, objectType, subs, highest = null) {
  const e = eds.addEntry(index, { parameterName: name, objectType });
  for (const [sub, subName, dataType, accessType, defaultValue, extra] of subs) {
    e.addSubObject(sub, { parameterName: subName, objectType: ObjectType.VAR, dataType,
      accessType, defaultValue, ...(extra || {}) });
  }
  if (highest !== null) e[0].value = highest;
  e[0].defaultValue = e[0].value;
  return e;
}

// Mapping entry value: index << 16 | sub << 8 | length in bits.
const mapEntry = (index, sub, bits) => ((index << 16) | (sub << 8) | bits) >>> 0;

// The drive's PDO set at power-on: the mapping the firmware's master uses (hal/canopen/cia301.hpp
// documents it; written here from that description): RPDO1 controlword + target velocity,
// TPDO1 statusword + velocity actual, TPDO2 position actual; RPDO2 and the rest unused. All
// synchronous (transmission type 1). `mapping` overrides it for the failure demonstration.
const kDefaultMapping = Object.freeze({
  rpdo: [[mapEntry(0x6040, 0, 16), mapEntry(0x60FF, 0, 32)], []],
  tpdo: [[mapEntry(0x6041, 0, 16), mapEntry(0x606C, 0, 32)], [mapEntry(0x6064, 0, 32)]],
});

function addPdo(eds, commIndex, cobId, transmit, entries) {
  const name = transmit ? 'TPDO' : 'RPDO';
  const n = commIndex - (transmit ? 0x1800 : 0x1400) + 1;
  const commSubs = [
    [1, `COB-ID used by ${name}${n}`, DataType.UNSIGNED32, RW, cobId],
    [2, 'transmission type', DataType.UNSIGNED8, RW, 1],
  ];
  if (transmit) commSubs.push([3, 'inhibit time', DataType.UNSIGNED16, RW, 0]);
  commSubs.push([5, 'event timer', DataType.UNSIGNED16, RW, 0]);
  if (transmit) commSubs.push([6, 'SYNC start value', DataType.UNSIGNED8, RW, 0]);
  rec(eds, commIndex, `${name}${n} communication parameter`, ObjectType.RECORD, commSubs);
  const mapSubs = [];
  for (let i = 1; i <= 8; ++i)
    mapSubs.push([i, `mapped object ${i}`, DataType.UNSIGNED32, RW, entries[i - 1] || 0]);
  rec(eds, commIndex + 0x200, `${name}${n} mapping parameter`, ObjectType.RECORD, mapSubs,
    entries.length);
}

function buildDriveEds(node, { masterId = 0x7F, mapping = kDefaultMapping } = {}) {
  const eds = new Eds();  // comes with 0x1000 (value 0), 0x1001 and 0x1018 (identity)
  eds.removeEntry(0x1000);
  v(eds, 0x1000, 'Device type', DataType.UNSIGNED32, CONST, kDeviceType);
  v(eds, 0x1005, 'COB-ID SYNC', DataType.UNSIGNED32, RW, 0x80);
  rec(eds, 0x1016, 'Consumer heartbeat time', ObjectType.ARRAY,
    [[1, 'Consumer heartbeat time 1', DataType.UNSIGNED32, RW, 0]]);
  v(eds, 0x1017, 'Producer heartbeat time', DataType.UNSIGNED16, RW, 0);
  // 0..2 defined (pre-operational, no change, stopped); 3..0x7F reserved.
  rec(eds, 0x1029, 'Error behavior', ObjectType.ARRAY,
    [[1, 'Communication error', DataType.UNSIGNED8, RW, 0, { highLimit: 2 }]]);
  // SDO server: CiA 301's default channel; the package stores the COB-IDs literally.
  eds.addSdoServerParameter(masterId, 0x580 + node, 0x600 + node, { saveDefault: true });
  // A PDO without mapped objects is not valid (COB-ID bit 31), as CiA 301 has unused PDOs.
  const cob = (base, entries) => ((entries.length ? 0 : 0x80000000) | (base + node)) >>> 0;
  for (let i = 0; i < 2; ++i) {
    addPdo(eds, 0x1400 + i, cob(i === 0 ? 0x200 : 0x300, mapping.rpdo[i]), false, mapping.rpdo[i]);
    addPdo(eds, 0x1800 + i, cob(i === 0 ? 0x180 : 0x280, mapping.tpdo[i]), true, mapping.tpdo[i]);
  }
  // CiA 402. 0x6007: 0 no action, 1 fault, 2 disable voltage, 3 quick stop (default 1).
  v(eds, 0x6007, 'Abort connection option code', DataType.INTEGER16, RW, 1,
    { lowLimit: 0, highLimit: 3 });
  v(eds, 0x603F, 'Error code', DataType.UNSIGNED16, RO, 0);
  v(eds, 0x6040, 'Controlword', DataType.UNSIGNED16, RW, 0, { pdoMapping: true });
  v(eds, 0x6041, 'Statusword', DataType.UNSIGNED16, RO, 0, { pdoMapping: true });
  v(eds, 0x6060, 'Modes of operation', DataType.INTEGER8, RW, 0, { pdoMapping: true });
  v(eds, 0x6061, 'Modes of operation display', DataType.INTEGER8, RO, 0, { pdoMapping: true });
  v(eds, 0x6064, 'Position actual value', DataType.INTEGER32, RO, 0, { pdoMapping: true });
  v(eds, 0x606C, 'Velocity actual value', DataType.INTEGER32, RO, 0, { pdoMapping: true });
  v(eds, 0x60FF, 'Target velocity', DataType.INTEGER32, RW, 0, { pdoMapping: true });
  v(eds, 0x6502, 'Supported drive modes', DataType.UNSIGNED32, RO, (1 << 2) | (1 << 8));  // pv, csv
  return eds;
}

// CiA 301 reset: every object back to its power-on value. The package restores top-level
// objects; the sub-entries of records and arrays (PDO parameters, 0x1016, 0x1029) are ours.
function restoreRecords(eds) {
  for (const entry of eds.values()) {
    if (!entry.subNumber) continue;
    for (let sub = 0; sub <= 0xFF; ++sub) {
      const s = entry.at(sub);
      if (s && s.defaultValue !== undefined) s.value = s.defaultValue;
    }
  }
}

function resolve(eds, index, sub) {
  const e = eds.getEntry(index);
  if (!e) return null;
  return e.subNumber ? e.at(sub) || null : e;
}

// Checks an expedited download (command byte, index, sub, data) against the dictionary.
// Returns 0 to let the package serve it, or a CiA 301 abort code. Unknown objects, missing
// sub-indices and read-only objects are left to the package (it answers those correctly).
function sdoDownloadCheck(eds, data) {
  const cmd = data[0];
  if ((cmd >> 5) !== 1 || (cmd & 0x02) === 0) return 0;  // not an expedited download initiate
  const index = data.readUInt16LE(1);
  const sub = data[3];
  const entry = resolve(eds, index, sub);
  if (!entry || entry.accessType === RO || entry.accessType === CONST) return 0;
  const size = kSizeOf[entry.dataType];
  if (size === undefined) return 0;
  const indicated = (cmd & 0x01) ? 4 - ((cmd >> 2) & 0x03) : size;  // no size: the object's
  if (indicated > size) return Abort.LENGTH_TOO_HIGH;
  if (indicated < size) return Abort.LENGTH_TOO_LOW;
  const raw = data.subarray(4, 4 + size);
  const signed = [DataType.INTEGER8, DataType.INTEGER16, DataType.INTEGER32].includes(entry.dataType);
  const value = signed ? raw.readIntLE(0, size) : raw.readUIntLE(0, size);
  if (entry.highLimit !== undefined && value > entry.highLimit) return Abort.VALUE_HIGH;
  if (entry.lowLimit !== undefined && value < entry.lowLimit) return Abort.VALUE_LOW;
  if (index === 0x6060 && !kSupportedModes.includes(value)) return Abort.VALUE_INVALID;
  const isMapping = (index >= 0x1600 && index <= 0x17FF) || (index >= 0x1A00 && index <= 0x1BFF);
  if (isMapping) {
    const map = eds.getEntry(index);
    if (sub >= 1 && sub <= 8) {
      if (value === 0) return 0;
      const target = resolve(eds, value >>> 16, (value >>> 8) & 0xFF);
      const bits = value & 0xFF;
      const transmit = index >= 0x1A00;
      // Mappable, in the right direction (an RPDO writes the object), with its own length.
      if (!target || !target.pdoMapping || (!transmit && target.accessType === RO) ||
          bits !== 8 * (kSizeOf[target.dataType] || 0))
        return Abort.CANNOT_MAP;
    } else if (sub === 0) {
      if (value > 8) return Abort.VALUE_HIGH;
      let bits = 0;
      for (let i = 1; i <= value; ++i) bits += map.at(i).value & 0xFF;
      if (bits > 64) return Abort.PDO_LENGTH;
    }
  }
  return 0;
}

function abortFrame(node, data, code) {
  const b = Buffer.alloc(8);
  b[0] = 0x80;
  data.copy(b, 1, 1, 4);
  b.writeUInt32LE(code >>> 0, 4);
  return { id: 0x580 + node, data: b };
}

module.exports = { buildDriveEds, restoreRecords, sdoDownloadCheck, abortFrame, mapEntry,
  kDefaultMapping, kDeviceType, Abort };
