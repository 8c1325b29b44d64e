'use strict';
// Direction 1 of the independent-peer test: CiA 402 wheel drives made of a CANopen stack we did
// not write (the `canopen` npm package: object dictionary, SDO server, PDOs, NMT, heartbeat
// producer and consumer) on SocketCAN (the `socketcan` package), for the firmware's master to
// bring up, configure, enable and drive. What this file adds is only what the package has no
// notion of: the CiA 402 power state machine and velocity loop (cia402.js), the boot-up message
// (the package changes state after a reset but sends none), and the CiA 301 checks of an SDO
// download the package does not make (od.js, sdoDownloadCheck).
//
//   node js_drives.js --can vcan0|fake --nodes 1,2,3,4 [--master 127] [--duration S]
//
// One raw socket for all nodes (faster under QEMU's TCG than one per node); frames are
// dispatched by COB-ID. At each SYNC a drive first applies the controlword received by RPDO and
// advances its velocity loop, then the package sends the synchronous TPDOs. A peer slower than
// the bus works off its backlog one cycle at a time (drain(): skipped SYNCs are counted).
// Output, one line each: `js-drives ready nodes=...`, `js-drive t=S node=N nmt=STATE`,
// `js-drive t=S node=N state=STATE sw=0x....`, `js-drive-sdo t=S node=N 0xIIII:SS=VALUE` for
// every object the master wrote, `js-drive-abort t=S node=N 0xIIII:SS code=0x........`,
// `js-drive-rate t=S node=N ...` once a second, and at exit `js-drive-summary node=N ...`.
const { Device, NmtState } = require('canopen');
const { Drive402, State } = require('./cia402');
const { buildDriveEds, restoreRecords, sdoDownloadCheck, abortFrame } = require('./od');

function parseArgs(argv) {
  const a = { can: 'vcan0', nodes: [1, 2, 3, 4], master: 0x7F, duration: 0 };
  for (let i = 2; i < argv.length; i += 2) {
    const k = argv[i];
    const val = argv[i + 1];
    if (val === undefined) throw new Error(`js_drives.js: ${k} needs a value`);
    if (k === '--can') a.can = val;
    else if (k === '--nodes') a.nodes = val.split(',').map(Number);
    else if (k === '--master') a.master = Number(val);
    else if (k === '--duration') a.duration = Number(val);
    else throw new Error(`js_drives.js: unknown option ${k}`);
  }
  for (const n of a.nodes) {
    if (!Number.isInteger(n) || n < 1 || n > 127)
      throw new Error(`js_drives.js: --nodes: ${n} is not a node id 1..127`);
  }
  return a;
}

const args = parseArgs(process.argv);
const t0 = process.hrtime.bigint();
const now = () => Number(process.hrtime.bigint() - t0) / 1e9;
const ts = () => now().toFixed(3);
const hex = (x, d) => '0x' + (x >>> 0).toString(16).toUpperCase().padStart(d, '0');
const kVelUnitRadps = 0.001;  // one unit of 0x60FF / 0x606C (the firmware's default: mrad/s)
const kPosUnitRad = 0.001;

// --can fake: no socket (the host has no CAN): frames are read from stdin as candump-style
// `ID#HEX` lines and every frame sent is printed as `tx ID#HEX` (test_js_peer.js drives it).
class FakeChannel extends require('events') {
  start() {
    require('readline').createInterface({ input: process.stdin }).on('line', (line) => {
      const m = /^([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)$/.exec(line.trim());
      if (m) this.emit('onMessage', { id: parseInt(m[1], 16), data: Buffer.from(m[2], 'hex') });
      else if (line.trim() === 'exit') finish();
    });
  }
  stop() {}
  send(m) {
    console.log(`tx ${m.id.toString(16).toUpperCase().padStart(3, '0')}#${m.data.toString('hex').toUpperCase()}`);
  }
}
const channel = args.can === 'fake' ? new FakeChannel() : require('socketcan').createRawChannel(args.can, false);
const drives = new Map();  // node -> { dev, d402, stats }

function send(msg) {
  try {
    channel.send({ id: msg.id, ext: false, rtr: false, data: msg.data || Buffer.alloc(0) });
  } catch (e) {
    console.log(`js-drives send-failed id=${hex(msg.id, 3)} ${e.message}`);
  }
}

function makeDrive(node) {
  const eds = buildDriveEds(node, { masterId: args.master });
  const dev = new Device({ id: node, eds, enableLss: false });
  const d402 = new Drive402();
  const st = { node, syncs: 0, syncsCoalesced: 0, rpdos: 0, rpdosSeen: 0, tpdos: 0, bootUps: 0,
    sdoWrites: 0, aborts: 0, maxTarget: 0, maxActual: 0, enabledSyncs: 0, followed: 0,
    states: new Set(), nmt: '', consumerTimeouts: 0, lastSync: 0, lastRate: 0, syncsAtRate: 0 };
  dev.addListener('message', (m) => {
    if (m.id === 0x180 + node || m.id === 0x280 + node) st.tpdos += 1;
    send(m);
  });
  const nmtName = (s) => ({ [NmtState.INITIALIZING]: 'initialising',
    [NmtState.PRE_OPERATIONAL]: 'pre_operational', [NmtState.OPERATIONAL]: 'operational',
    [NmtState.STOPPED]: 'stopped' }[s] || String(s));
  dev.nmt.addListener('changeState', (s) => {
    const name = nmtName(s);
    console.log(`js-drive t=${ts()} node=${node} nmt=${name}`);
    if (s === NmtState.PRE_OPERATIONAL && st.nmt === 'initialising') {
      // CiA 301 boot-up: the heartbeat COB-ID with state 0, once, on entering pre-operational.
      send({ id: 0x700 + node, data: Buffer.from([0]) });
      st.bootUps += 1;
    }
    // The connection ends while enabled (NMT stop / pre-operational): the 0x6007 reaction.
    if ((s === NmtState.STOPPED || s === NmtState.PRE_OPERATIONAL) &&
        d402.state === State.OPERATION_ENABLED)
      abortConnection(node, 'nmt ' + name);
    st.nmt = name;
  });
  // NMT reset node / communication: the package restores top-level objects; records and the
  // application (CiA 402 state, mode display) are restored here.
  dev.nmt.addListener('reset', () => {
    restoreRecords(eds);
    d402.reset();
    publish(node);
  });
  // The master's heartbeat lost (0x1016:01): CiA 402's 0x6007 reaction.
  dev.nmt.addListener('timeout', (id) => {
    st.consumerTimeouts += 1;
    console.log(`js-drive t=${ts()} node=${node} heartbeat-timeout from=${id}`);
    abortConnection(node, 'heartbeat');
  });
  // 0x6061 mirrors an accepted 0x6060 at once (the master reads it right after writing).
  eds.getEntry(0x6060).addListener('update', (o) => { eds.getEntry(0x6061).value = o.value; });
  // A PDO remapped by SDO while operational is picked up only after the package re-reads it.
  for (const index of [0x1400, 0x1401, 0x1600, 0x1601, 0x1800, 0x1801, 0x1A00, 0x1A01]) {
    eds.getEntry(index).addListener('update', () => {
      if (dev.nmt.state === NmtState.OPERATIONAL) { dev.pdo.stop(); dev.pdo.start(); }
    });
  }
  drives.set(node, { dev, d402, st, eds });
  d402.reset();
  publish(node);
  st.nmt = 'initialising';
  dev.start();  // -> pre-operational (and the boot-up above)
}

function abortConnection(node, why) {
  const { dev, d402 } = drives.get(node);
  const code = dev.getValue(0x6007);
  console.log(`js-drive t=${ts()} node=${node} connection-lost=${why} reaction=${code}`);
  if (code === 1) d402.fault();
  else if (code === 2) d402.reset();  // disable voltage: switch on disabled
  else if (code === 3 && d402.state === State.OPERATION_ENABLED) d402.apply(0x0002);
  publish(node);
}

// Statusword and actual values into the dictionary (what the next TPDOs carry).
function publish(node) {
  const { dev, d402, st } = drives.get(node);
  const sw = d402.statusword();
  const eds = dev.eds;
  eds.getEntry(0x6041).value = sw;
  const vel = Math.round(d402.velocityRadps / kVelUnitRadps);
  eds.getEntry(0x606C).value = vel;
  eds.getEntry(0x6064).value = Math.round(d402.positionRad / kPosUnitRad) | 0;
  if (st.lastState !== d402.state) {
    console.log(`js-drive t=${ts()} node=${node} state=${d402.state} sw=${hex(sw, 4)}`);
    st.states.add(d402.state);
    st.lastState = d402.state;
  }
}

function onSync(node, tS) {
  const { dev, d402, st } = drives.get(node);
  if (dev.nmt.state !== NmtState.OPERATIONAL) return;
  st.syncs += 1;
  const dt = st.lastSync > 0 ? Math.min(0.1, tS - st.lastSync) : 0.005;
  st.lastSync = tS;
  d402.apply(dev.getValue(0x6040));
  const targetUnits = dev.getValue(0x60FF);
  const target = targetUnits * kVelUnitRadps;
  d402.step(dt, target);
  publish(node);
  const actualUnits = Math.round(d402.velocityRadps / kVelUnitRadps);
  st.maxTarget = Math.max(st.maxTarget, Math.abs(targetUnits));
  st.maxActual = Math.max(st.maxActual, Math.abs(actualUnits));
  if (d402.state === State.OPERATION_ENABLED) st.enabledSyncs += 1;
  // Velocity actual follows a real target (>= 0.5 rad/s) within 10 %.
  if (Math.abs(targetUnits) >= 500 && Math.abs(actualUnits - targetUnits) <= 0.1 * Math.abs(targetUnits))
    st.followed += 1;
  if (tS - st.lastRate >= 1.0) {
    console.log(`js-drive-rate t=${ts()} node=${node} syncs_per_s=${
      ((st.syncs - st.syncsAtRate) / (tS - st.lastRate || 1)).toFixed(0)} cw=${hex(d402.lastCw, 4)} state=${
      d402.state} target_mradps=${targetUnits} actual_mradps=${actualUnits}`);
    st.lastRate = tS;
    st.syncsAtRate = st.syncs;
  }
}

function describeWrite(node, data) {
  const index = data.readUInt16LE(1);
  const sub = data[3];
  const n = (data[0] & 0x01) ? 4 - ((data[0] >> 2) & 0x03) : 4;
  return `${hex(index, 4)}:${hex(sub, 2).slice(2)}=${hex(data.readUIntLE(4, n), 2 * n)}`;
}

// One frame in order (NMT, SDO, PDO, heartbeat); SYNCs are handled by drain().
function dispatch(msg) {
  const id = msg.id;
  if (id === 0x000 || (id >= 0x700 && id <= 0x77F) || id === 0x080) {
    for (const { dev } of drives.values()) dev.receive(msg);
    return;
  }
  const node = id & 0x7F;
  const d = drives.get(node);
  if (!d) return;
  if (id === 0x600 + node) {
    const code = sdoDownloadCheck(d.eds, msg.data);
    const isDownload = (msg.data[0] >> 5) === 1 && (msg.data[0] & 0x02);
    if (code !== 0) {
      d.st.aborts += 1;
      console.log(`js-drive-abort t=${ts()} node=${node} ${describeWrite(node, msg.data)} code=${hex(code, 8)}`);
      send(abortFrame(node, msg.data, code));
      return;
    }
    d.dev.receive(msg);  // the answer first, the log line after it
    if (isDownload) {
      d.st.sdoWrites += 1;
      console.log(`js-drive-sdo t=${ts()} node=${node} ${describeWrite(node, msg.data)}`);
    }
    return;
  }
  if (id === 0x200 + node || id === 0x300 + node) d.st.rpdos += 1;
  d.dev.receive(msg);
}

// The socketcan addon reads the socket dry in one callback before the event loop moves on: a
// peer slower than the bus (this one under TCG: the firmware sends ~1100 frames/s) would never
// leave that loop, and its heartbeat timers would stop. So a frame is only queued there, and
// the queue is worked off once per event-loop turn: NMT and SDO in order, the newest RPDO and
// heartbeat per COB-ID, and one drive cycle for however many SYNCs came (a drive that misses
// cycles, counted as syncs_coalesced), like a drive whose cycle is longer than the bus's.
let queue = [];
function drain() {
  const q = queue;
  queue = [];
  const latest = new Map();
  let syncs = 0;
  for (const m of q) {
    const id = m.id;
    if (id === 0x080 && m.data.length <= 1) {
      syncs += 1;
      latest.set('sync', m);
    } else if ((id >= 0x200 && id <= 0x3FF) || (id >= 0x700 && id <= 0x77F)) {
      latest.delete(id);  // keep arrival order among the newest ones
      latest.set(id, m);
      if (id < 0x400) { const d = drives.get(id & 0x7F); if (d) d.st.rpdosSeen += 1; }
    } else {
      dispatch(m);
    }
  }
  const sync = latest.get('sync');
  latest.delete('sync');
  for (const m of latest.values()) dispatch(m);
  if (sync) {
    const tS = now();
    for (const node of drives.keys()) {
      onSync(node, tS);
      drives.get(node).st.syncsCoalesced += syncs - 1;
    }
    for (const { dev } of drives.values()) dev.receive(sync);
  }
}
const cyclic = (id) => id === 0x080 || (id >= 0x200 && id <= 0x3FF) || (id >= 0x700 && id <= 0x77F);
channel.addListener('onMessage', (msg) => {
  if (msg.ext || msg.rtr || msg.err) return;
  const m = { id: msg.id, data: msg.data };
  // NMT and SDO with nothing queued before them: at once (the master's SDO timeout is short).
  if (queue.length === 0 && !cyclic(m.id)) { dispatch(m); return; }
  if (queue.length === 0) setImmediate(drain);
  queue.push(m);
});

function summary() {
  for (const { st } of drives.values()) {
    console.log(`js-drive-summary node=${st.node} boot_ups=${st.bootUps} sdo_writes=${st.sdoWrites
    } sdo_aborts=${st.aborts} syncs=${st.syncs} syncs_coalesced=${st.syncsCoalesced} rpdos_seen=${st.rpdosSeen} rpdos=${st.rpdos} tpdos=${st.tpdos} enabled_syncs=${
      st.enabledSyncs} max_abs_target_mradps=${st.maxTarget} max_abs_actual_mradps=${st.maxActual
    } followed_syncs=${st.followed} consumer_timeouts=${st.consumerTimeouts} states=${[...st.states].join(',')}`);
  }
}

function finish() {
  summary();
  channel.stop();
  process.exit(0);
}
process.on('SIGTERM', finish);
process.on('SIGINT', finish);
process.on('uncaughtException', (e) => {
  // The package throwing inside a handler is a failed peer, reported as such.
  console.log(`js-drives FATAL ${e.stack}`);
  summary();
  process.exit(3);
});

channel.start();
for (const n of args.nodes) makeDrive(n);
console.log(`js-drives ready nodes=${args.nodes.join(',')} can=${args.can}`);
if (args.duration > 0) setTimeout(finish, args.duration * 1000);
