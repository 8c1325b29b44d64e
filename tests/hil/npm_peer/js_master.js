'use strict';
// Direction 2 of the independent-peer test: a CANopen master made of a stack we did not write
// (the `canopen` npm package: NMT commands, heartbeat producer and consumer, SDO client, PDO
// encoding and decoding, SYNC) on SocketCAN, against our drive emulator (tandem-drive-sim).
// The sequence is CiA 301 / CiA 402 as a master would run it; only the checks are ours:
//   NMT reset node, boot-up; SDO 0x1000 device type (CiA 402); 0x6060 = 9 (cyclic synchronous
//   velocity) and 0x6061 read back; 0x1017 (drive heartbeat) and 0x1016:01 (the drive consumes
//   ours) written and read back; the PDO mapping by SDO when the drive has the mapping objects
//   (CiA 301 procedure: PDO invalid, sub 0 = 0, entries, sub 0 = n, valid) or its fixed default
//   mapping otherwise; NMT start, heartbeat operational; then at SYNC_HZ: RPDO1 controlword +
//   target velocity, SYNC; shutdown, switch on, enable operation from the TPDO1 statusword; a
//   target velocity held until TPDO1's velocity actual follows it; disable operation.
//
//   node js_master.js --can vcan0 --nodes 1,2 [--master 127] [--require-mapping]
//
// Every object is read back with the data type CiA 301/402 give it (the upload's length is
// checked, not assumed). Output: `js-master step ...` lines, `js-master FAIL node=N what`
// (exit 1) or `js-master PASS ...` (exit 0), and `js-master summary ...`.
const can = require('socketcan');
const { Device, Eds, DataType, ObjectType, AccessType, NmtState } = require('canopen');
const { decodeStatusword } = require('./cia402');

function parseArgs(argv) {
  const a = { can: 'vcan0', nodes: [1, 2], master: 0x7F, requireMapping: false };
  for (let i = 2; i < argv.length; ++i) {
    const k = argv[i];
    if (k === '--require-mapping') { a.requireMapping = true; continue; }
    const val = argv[++i];
    if (val === undefined) throw new Error(`js_master.js: ${k} needs a value`);
    if (k === '--can') a.can = val;
    else if (k === '--nodes') a.nodes = val.split(',').map(Number);
    else if (k === '--master') a.master = Number(val);
    else throw new Error(`js_master.js: unknown option ${k}`);
  }
  return a;
}
const args = parseArgs(process.argv);
const t0 = Date.now();
const ts = () => ((Date.now() - t0) / 1000).toFixed(3);
const hex = (x, d) => '0x' + (x >>> 0).toString(16).toUpperCase().padStart(d, '0');
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const log = (s) => console.log(`js-master t=${ts()} ${s}`);

const kSdoTimeoutMs = 1500;     // TCG: a response can take a few hundred ms
const kSyncPeriodMs = 20;       // 50 Hz: modest, the JavaScript side is slow under TCG
const kDriveHeartbeatMs = 20;   // written to each drive's 0x1017
const kMasterHeartbeatMs = 100; // our producer
const kConsumerMs = 3000;       // each drive's 0x1016:01 for our heartbeat (TCG stalls)
const kTargets = [2000, -1500, 1200, -800];  // mrad/s per node in order (0x60FF units)

class Fail extends Error {}
function fail(node, what) { throw new Fail(`node=${node} ${what}`); }

// --- the master's own dictionary: SDO clients, heartbeat, SYNC and the PDOs' local objects.
const eds = new Eds();
eds.addEntry(0x1017, { parameterName: 'Producer heartbeat time', dataType: DataType.UNSIGNED16,
  accessType: AccessType.READ_WRITE, defaultValue: 0 });
eds.setSyncCobId(0x80);
eds.setSyncGenerationEnable(true);
const local = (node, k) => 0x2000 + node * 0x10 + k;  // 0 cw, 1 target, 2 sw, 3 vel, 4 pos
for (const node of args.nodes) {
  eds.addSdoClientParameter(node, 0x600 + node, 0x580 + node);
  eds.addHeartbeatConsumer(node, 5 * kDriveHeartbeatMs + 1000);
  const add = (k, name, dataType) => eds.addEntry(local(node, k), { parameterName: `${name} ${node}`,
    objectType: ObjectType.VAR, dataType, accessType: AccessType.READ_WRITE, pdoMapping: true, defaultValue: 0 });
  const cw = add(0, 'controlword', DataType.UNSIGNED16);
  const tv = add(1, 'target velocity', DataType.INTEGER32);
  const sw = add(2, 'statusword', DataType.UNSIGNED16);
  const va = add(3, 'velocity actual', DataType.INTEGER32);
  const pa = add(4, 'position actual', DataType.INTEGER32);
  // Our TPDO = the drive's RPDO1; sent only by pdo.write() in the cycle (synchronous type, and
  // the master receives no SYNC of its own).
  eds.addTransmitPdo({ cobId: 0x200 + node, transmissionType: 1, dataObjects: [cw, tv] });
  eds.addReceivePdo({ cobId: 0x180 + node, transmissionType: 1, dataObjects: [sw, va] });
  eds.addReceivePdo({ cobId: 0x280 + node, transmissionType: 1, dataObjects: [pa] });
}
const dev = new Device({ id: args.master, eds, enableLss: false });
const channel = can.createRawChannel(args.can, false);
dev.addListener('message', (m) => {
  try { channel.send({ id: m.id, ext: false, rtr: false, data: m.data || Buffer.alloc(0) }); }
  catch (e) { log(`send-failed id=${hex(m.id, 3)} ${e.message}`); }
});
const tpdo1 = new Map();  // node -> { count, len, t }
channel.addListener('onMessage', (msg) => {
  if (msg.ext || msg.rtr || msg.err) return;
  const node = msg.id - 0x180;
  if (tpdo1.has(node)) { const s = tpdo1.get(node); s.count += 1; s.len = msg.data.length; }
  dev.receive({ id: msg.id, data: msg.data });
});
const hb = new Map();  // node -> { state, bootUps }
dev.nmt.addListener('heartbeat', ({ deviceId, state }) => {
  const h = hb.get(deviceId);
  if (!h) return;
  h.state = state;
  if (state === 0) h.bootUps += 1;
});
dev.nmt.addListener('timeout', (id) => log(`heartbeat-timeout node=${id}`));

async function waitFor(what, ms, cond) {
  const until = Date.now() + ms;
  while (Date.now() < until) {
    if (cond()) return true;
    await sleep(10);
  }
  return cond();
}

// SDO with the object's CiA data type: the raw bytes are checked for the type's length.
async function upload(node, index, sub, bytes, what) {
  let raw;
  try {
    raw = await dev.sdo.upload({ serverId: node, index, subIndex: sub, timeout: kSdoTimeoutMs });
  } catch (e) { fail(node, `SDO upload of ${what} (${hex(index, 4)}:${sub}) failed: ${e.message}`); }
  if (!Buffer.isBuffer(raw) || raw.length !== bytes)
    fail(node, `${what} (${hex(index, 4)}:${sub}): ${raw ? raw.length : 0} bytes, expected ${bytes} (its CiA data type)`);
  return bytes === 1 && (index === 0x6060 || index === 0x6061) ? raw.readInt8(0) : raw.readUIntLE(0, bytes);
}
async function download(node, index, sub, value, bytes, what) {
  const data = Buffer.alloc(bytes);
  if (bytes === 1 && value < 0) data.writeInt8(value); else data.writeUIntLE(value >>> 0, 0, bytes);
  try {
    await dev.sdo.download({ serverId: node, index, subIndex: sub, data, timeout: kSdoTimeoutMs });
  } catch (e) { fail(node, `SDO download of ${what} (${hex(index, 4)}:${sub}) = ${hex(value, 2 * bytes)} failed: ${e.message}`); }
}
async function writeVerified(node, index, sub, value, bytes, what) {
  await download(node, index, sub, value, bytes, what);
  const back = await upload(node, index, sub, bytes, what);
  if ((back >>> 0) !== (value >>> 0))
    fail(node, `${what} (${hex(index, 4)}:${sub}): wrote ${hex(value, 2 * bytes)}, read back ${hex(back, 2 * bytes)}`);
}

const mapValue = (index, sub, bits) => ((index << 16) | (sub << 8) | bits) >>> 0;
// CiA 301 7.5.2.35/36: invalidate the PDO, clear its mapping, write the entries, set the count,
// validate; each step read back.
async function mapPdo(node, commIndex, cobId, entries, what) {
  await writeVerified(node, commIndex, 1, (0x80000000 | cobId) >>> 0, 4, `${what} COB-ID (invalid)`);
  await writeVerified(node, commIndex, 2, 1, 1, `${what} transmission type`);
  await writeVerified(node, commIndex + 0x200, 0, 0, 1, `${what} mapping count (0)`);
  for (let i = 0; i < entries.length; ++i)
    await writeVerified(node, commIndex + 0x200, i + 1, entries[i], 4, `${what} mapped object ${i + 1}`);
  await writeVerified(node, commIndex + 0x200, 0, entries.length, 1, `${what} mapping count`);
  await writeVerified(node, commIndex, 1, cobId, 4, `${what} COB-ID (valid)`);
}

async function configure(node) {
  const type = await upload(node, 0x1000, 0, 4, 'device type');
  if ((type & 0xFFFF) !== 0x0192) fail(node, `device type ${hex(type, 8)}: expected a CiA 402 device (low 16 bits 0x0192)`);
  log(`step node=${node} device_type=${hex(type, 8)}`);
  await download(node, 0x6060, 0, 9, 1, 'mode of operation');  // INTEGER8
  const mode = await upload(node, 0x6061, 0, 1, 'mode display');
  if (mode !== 9) fail(node, `0x6061 mode display = ${mode}, expected 9 (cyclic synchronous velocity)`);
  await writeVerified(node, 0x1017, 0, kDriveHeartbeatMs, 2, 'producer heartbeat time');
  await writeVerified(node, 0x1016, 1, ((args.master << 16) | kConsumerMs) >>> 0, 4, 'consumer heartbeat time');
  log(`step node=${node} mode=9 heartbeat_ms=${kDriveHeartbeatMs} consumer=${hex((args.master << 16) | kConsumerMs, 8)}`);
  // The mapping objects: present once the emulator maps PDOs by SDO (CiA 301), else its fixed
  // default mapping (hal/canopen/cia301.hpp) is what we decode.
  let present = true;
  try {
    await dev.sdo.upload({ serverId: node, index: 0x1600, subIndex: 0, timeout: kSdoTimeoutMs });
  } catch (e) {
    if (e.code !== 0x06020000) fail(node, `SDO upload of the RPDO1 mapping count (0x1600:0) failed: ${e.message}`);
    present = false;
  }
  if (!present) {
    if (args.requireMapping) fail(node, '0x1600 RPDO1 mapping: object does not exist (abort 0x06020000), --require-mapping given');
    log(`step node=${node} mapping=fixed (no 0x1600/0x1A00 objects: the emulator's default mapping)`);
    return 'fixed';
  }
  await mapPdo(node, 0x1400, 0x200 + node, [mapValue(0x6040, 0, 16), mapValue(0x60FF, 0, 32)], 'RPDO1');
  await mapPdo(node, 0x1800, 0x180 + node, [mapValue(0x6041, 0, 16), mapValue(0x606C, 0, 32)], 'TPDO1');
  await mapPdo(node, 0x1801, 0x280 + node, [mapValue(0x6064, 0, 32)], 'TPDO2');
  log(`step node=${node} mapping=sdo RPDO1=6040/16,60FF/32 TPDO1=6041/16,606C/32 TPDO2=6064/32`);
  return 'sdo';
}

// The master's side of CiA 402's state machine: the next controlword from the statusword.
function controlword(state, enable) {
  if (!enable) return state === 'operation_enabled' ? 0x0007 : 0x0006;  // disable operation
  switch (state) {
    case 'switch_on_disabled': return 0x0006;  // shutdown
    case 'ready_to_switch_on': return 0x0007;  // switch on
    case 'switched_on': case 'operation_enabled': return 0x000F;  // enable operation
    default: return 0x0000;  // not ready / fault: disable voltage
  }
}

// The same through another channel: statusword 0x6041 (UNSIGNED16) and velocity actual 0x606C
// (INTEGER32) uploaded by SDO while the drive runs, the velocity within 5 % of its target.
async function verifyBySdo(target) {
  for (const n of args.nodes) {
    const sw = await upload(n, 0x6041, 0, 2, 'statusword');
    if (decodeStatusword(sw) !== 'operation_enabled')
      fail(n, `0x6041 statusword by SDO = ${hex(sw, 4)} (${decodeStatusword(sw)}), expected operation enabled`);
    const v = (await upload(n, 0x606C, 0, 4, 'velocity actual')) | 0;
    const t = target.get(n);
    if (Math.abs(v - t) > 0.05 * Math.abs(t))
      fail(n, `0x606C velocity actual by SDO = ${v} mrad/s, expected ${t} within 5 %`);
    log(`step node=${n} sdo statusword=${hex(sw, 4)} velocity_actual_mradps=${v}`);
  }
}

async function main() {
  for (const n of args.nodes) { hb.set(n, { state: null, bootUps: 0 }); tpdo1.set(n, { count: 0, len: 0 }); }
  channel.start();
  dev.start();
  dev.nmt.startNode();  // our own NMT state: operational, so our PDOs run
  eds.getEntry(0x1017).value = kMasterHeartbeatMs;
  for (const n of args.nodes) dev.nmt.resetNode(n);
  if (!await waitFor('boot-up', 5000, () => args.nodes.every((n) => hb.get(n).bootUps > 0)))
    fail(args.nodes.find((n) => hb.get(n).bootUps === 0), 'no boot-up (0x700+node, state 0) within 5 s of NMT reset node');
  log(`step boot-up nodes=${args.nodes.join(',')}`);
  const mapping = {};
  for (const n of args.nodes) mapping[n] = await configure(n);
  for (const n of args.nodes) dev.nmt.startNode(n);
  if (!await waitFor('operational', 5000, () => args.nodes.every((n) => hb.get(n).state === NmtState.OPERATIONAL)))
    fail(args.nodes.find((n) => hb.get(n).state !== NmtState.OPERATIONAL), 'heartbeat not operational within 5 s of NMT start');
  log('step nmt=operational');

  // The cycle: RPDOs, then SYNC; the drives answer with TPDO1/TPDO2 after the SYNC.
  const target = new Map(args.nodes.map((n, i) => [n, kTargets[i % kTargets.length]]));
  const st = new Map(args.nodes.map((n) => [n, { enabledAt: 0, followed: 0, lastState: '', maxVel: 0 }]));
  let phase = 'enable', syncs = 0;
  const phaseStart = Date.now();
  let done = false, why = '';
  const timer = setInterval(() => {
    for (const n of args.nodes) {
      const s = st.get(n);
      const state = decodeStatusword(eds.getEntry(local(n, 2)).value);
      if (state !== s.lastState) { log(`node=${n} state=${state}`); s.lastState = state; }
      const enabled = state === 'operation_enabled';
      if (enabled && !s.enabledAt) s.enabledAt = Date.now();
      const driving = phase === 'enable' || phase === 'verify';
      eds.getEntry(local(n, 0)).value = controlword(state, driving);
      eds.getEntry(local(n, 1)).value = driving && enabled ? target.get(n) : 0;
      const vel = eds.getEntry(local(n, 3)).value;
      s.maxVel = Math.max(s.maxVel, Math.abs(vel));
      if (enabled && Math.abs(vel - target.get(n)) <= 0.05 * Math.abs(target.get(n))) s.followed += 1;
      dev.pdo.write(0x200 + n);
    }
    dev.sync.write();
    syncs += 1;
    const all = [...st.values()];
    if (phase === 'enable' && all.every((s) => s.followed >= 10)) {
      phase = 'verify';  // still enabled and driven while the SDO reads run
      log('step velocity followed on every node (TPDO1); reading it by SDO');
      verifyBySdo(target).then(() => { phase = 'disable'; log('step disable operation'); },
        (e) => { why = e.message; done = true; });
    }
    if (phase === 'disable' && all.every((s) => s.lastState === 'switched_on')) { done = true; }
    if (Date.now() - phaseStart > 30000) { done = true; why = `phase ${phase} not finished within 30 s`; }
    if (done) clearInterval(timer);
  }, kSyncPeriodMs);
  await waitFor('cycle', 40000, () => done);
  for (const n of args.nodes) {
    const s = st.get(n), t = tpdo1.get(n);
    log(`summary node=${n} mapping=${mapping[n]} tpdo1=${t.count} tpdo1_len=${t.len} followed=${s.followed} max_velocity_mradps=${s.maxVel} target_mradps=${target.get(n)} state=${s.lastState}`);
    if (t.len !== 6) fail(n, `TPDO1 ${hex(0x180 + n, 3)} carries ${t.len} bytes, expected 6 (statusword u16 + velocity actual i32)`);
    if (s.followed < 10) fail(n, `velocity actual never followed the target ${target.get(n)} mrad/s within 5 % (max |v| ${s.maxVel})`);
  }
  if (why) throw new Fail(why);
  for (const n of args.nodes) dev.nmt.stopNode(n);
  console.log(`js-master PASS nodes=${args.nodes.join(',')} syncs=${syncs} mapping=${Object.values(mapping).join(',')} t=${ts()}`);
}

main().then(() => { channel.stop(); process.exit(0); }, (e) => {
  console.log(`js-master FAIL ${e instanceof Fail ? e.message : e.stack}`);
  channel.stop();
  process.exit(1);
});
