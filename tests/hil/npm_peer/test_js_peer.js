'use strict';
// Host-side test of the JavaScript peer (no CAN needed): the CiA 402 state machine, the SDO
// download checks, and js_drives.js as a whole over its --can fake channel (frames as text on
// stdin/stdout), driven step by step like the firmware's master does it. Run by ctest as
// npm_peer_host (NODE_PATH = the installed packages): node --test test_js_peer.js
const test = require('node:test');
const assert = require('node:assert');
const { spawn } = require('node:child_process');
const path = require('node:path');
const { Drive402, State, decodeStatusword } = require('./cia402');
const { buildDriveEds, sdoDownloadCheck, mapEntry, Abort } = require('./od');

test('CiA 402: enable sequence, disable operation, quick stop, fault reset edge', () => {
  const d = new Drive402();
  d.reset();
  assert.strictEqual(d.state, State.SWITCH_ON_DISABLED);
  assert.strictEqual(d.statusword() & 0x4F, 0x40);
  d.apply(0x0007);  // switch on is not a transition from switch on disabled
  assert.strictEqual(d.state, State.SWITCH_ON_DISABLED);
  d.apply(0x0006);
  assert.strictEqual(d.state, State.READY);
  d.apply(0x000F);  // one transition per controlword: ready -> switched on only
  assert.strictEqual(d.state, State.SWITCHED_ON);
  d.apply(0x000F);
  assert.strictEqual(d.state, State.OPERATION_ENABLED);
  assert.strictEqual(decodeStatusword(d.statusword()), State.OPERATION_ENABLED);
  for (let i = 0; i < 100; ++i) d.step(0.005, 2.0);
  assert.ok(Math.abs(d.velocityRadps - 2.0) < 0.02, `velocity ${d.velocityRadps}`);
  d.apply(0x0007);  // disable operation
  assert.strictEqual(d.state, State.SWITCHED_ON);
  d.step(0.005, 2.0);
  assert.ok(d.velocityRadps < 2.0, 'target ignored outside operation enabled');
  d.apply(0x000F);
  d.apply(0x0002);  // quick stop
  assert.strictEqual(d.state, State.QUICK_STOP);
  for (let i = 0; i < 200; ++i) d.step(0.005, 2.0);
  assert.strictEqual(d.state, State.SWITCH_ON_DISABLED);
  d.fault();
  for (let i = 0; i < 10; ++i) d.step(0.005, 0);
  assert.strictEqual(d.state, State.FAULT);
  d.apply(0x0080);  // rising edge of bit 7
  assert.strictEqual(d.state, State.SWITCH_ON_DISABLED);
});

const sdo = (cmd, index, sub, value) => {
  const b = Buffer.alloc(8);
  b[0] = cmd; b.writeUInt16LE(index, 1); b[3] = sub; b.writeUInt32LE(value >>> 0, 4);
  return b;
};

test('SDO download checks: CiA 301 lengths, ranges and PDO mapping entries', () => {
  const eds = buildDriveEds(1);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x2B, 0x1017, 0, 10)), 0);  // u16, 2 bytes
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x2F, 0x1017, 0, 10)), Abort.LENGTH_TOO_LOW);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x23, 0x6060, 0, 9)), Abort.LENGTH_TOO_HIGH);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x2F, 0x6060, 0, 9)), 0);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x2F, 0x6060, 0, 8)), Abort.VALUE_INVALID);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x2B, 0x6007, 0, 4)), Abort.VALUE_HIGH);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x2F, 0x1029, 1, 3)), Abort.VALUE_HIGH);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x23, 0x1A00, 2, mapEntry(0x606C, 0, 32))), 0);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x23, 0x1A00, 2, mapEntry(0x606C, 0, 16))), Abort.CANNOT_MAP);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x23, 0x1600, 1, mapEntry(0x6041, 0, 16))), Abort.CANNOT_MAP);
  assert.strictEqual(sdoDownloadCheck(eds, sdo(0x23, 0x1600, 1, mapEntry(0x1234, 0, 16))), Abort.CANNOT_MAP);
});

// js_drives.js over the fake channel, one node: the firmware's start-up and enable sequence.
test('js_drives.js: boot-up, SDO configuration, NMT start, enable and drive by PDO', async () => {
  const child = spawn(process.execPath, [path.join(__dirname, 'js_drives.js'), '--can', 'fake',
    '--nodes', '5'], { env: process.env, stdio: ['pipe', 'pipe', 'inherit'] });
  const lines = [];
  let buf = '';
  child.stdout.on('data', (d) => {
    buf += d;
    const parts = buf.split('\n');
    buf = parts.pop();
    lines.push(...parts);
  });
  const wait = async (re, ms = 5000) => {
    const until = Date.now() + ms;
    for (;;) {
      const i = lines.findIndex((l) => re.test(l));
      if (i >= 0) return lines.splice(0, i + 1)[i];
      if (Date.now() > until) throw new Error(`no line ${re} within ${ms} ms; seen: ${lines.slice(-5).join(' | ')}`);
      await new Promise((r) => setTimeout(r, 5));
    }
  };
  const tx = (frame) => child.stdin.write(frame + '\n');
  try {
    await wait(/^js-drives ready/);
    tx('000#8105');  // NMT reset node 5
    await wait(/^tx 705#00$/);  // boot-up
    tx('605#4000100000000000');  // upload 0x1000
    await wait(/^tx 585#4200100092010200$/);  // 0x00020192 (the package indicates no size for 4 bytes)
    tx('605#2F60600009000000');  // 0x6060 = 9 (1 byte)
    await wait(/^tx 585#6060600000000000$/);
    tx('605#4061600000000000');  // upload 0x6061
    await wait(/^tx 585#4F61600009000000$/);  // 1 byte, 9
    tx('605#2F17100014000000');  // 0x1017 as 1 byte: too short for UNSIGNED16
    await wait(/^tx 585#8017100013000706$/);  // abort 0x06070013
    tx('605#2B17100064000000');  // 0x1017 = 100 ms (2 bytes)
    await wait(/^tx 585#6017100000000000$/);
    tx('000#0105');  // NMT start
    await wait(/nmt=operational/);
    const cycle = async (cw, target) => {  // RPDO1, SYNC -> TPDO1 (statusword, velocity actual)
      const b = Buffer.alloc(6);
      b.writeUInt16LE(cw, 0); b.writeInt32LE(target, 2);
      tx('205#' + b.toString('hex').toUpperCase());
      tx('080#');
      const l = await wait(/^tx 185#/);
      await new Promise((res) => setTimeout(res, 5));  // a SYNC period, for the velocity loop
      const d = Buffer.from(l.slice(7), 'hex');
      assert.strictEqual(d.length, 6, 'TPDO1 is statusword + velocity actual');
      return { sw: d.readUInt16LE(0), vel: d.readInt32LE(2) };
    };
    assert.strictEqual(decodeStatusword((await cycle(0x06, 0)).sw), State.READY);
    assert.strictEqual(decodeStatusword((await cycle(0x07, 0)).sw), State.SWITCHED_ON);
    assert.strictEqual(decodeStatusword((await cycle(0x0F, 0)).sw), State.OPERATION_ENABLED);
    let r;
    for (let i = 0; i < 60; ++i) r = await cycle(0x0F, 2000);
    assert.ok(r.vel > 1000 && r.vel <= 2000, `velocity actual ${r.vel} follows target 2000`);
  } finally {
    child.stdin.write('exit\n');
    await new Promise((r) => child.on('exit', r));
  }
  assert.ok(lines.some((l) => /^js-drive-summary node=5 .*sdo_aborts=1 /.test(l)), 'summary with one abort');
});
