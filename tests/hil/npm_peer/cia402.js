'use strict';
// The CiA 402 part of the JavaScript wheel drive (js_drives.js): the power state machine driven
// by the controlword and the velocity loop. Written from CiA 402 (state table and transitions,
// statusword bit patterns), not from the firmware's hal/canopen code, so that the firmware's
// master is checked against an independent reading of the profile. No CANopen I/O here: the
// `canopen` package carries the objects (0x6040, 0x6041, 0x60FF, 0x606C, 0x6064); this file only
// turns one applied controlword (at each SYNC) into the next state and statusword.

// Statusword values per state (CiA 402 table "statusword state bits"): bit 0 ready to switch on,
// 1 switched on, 2 operation enabled, 3 fault, 4 voltage enabled, 5 quick stop (1 = not active),
// 6 switch on disabled. Bit 9 (remote) is added by statusword().
const State = Object.freeze({
  NOT_READY: 'not_ready_to_switch_on',
  SWITCH_ON_DISABLED: 'switch_on_disabled',
  READY: 'ready_to_switch_on',
  SWITCHED_ON: 'switched_on',
  OPERATION_ENABLED: 'operation_enabled',
  QUICK_STOP: 'quick_stop_active',
  FAULT_REACTION: 'fault_reaction_active',
  FAULT: 'fault',
});

const kStatusBits = Object.freeze({
  [State.NOT_READY]: 0x0000,
  [State.SWITCH_ON_DISABLED]: 0x0040,
  [State.READY]: 0x0031,  // voltage enabled, quick stop not active
  [State.SWITCHED_ON]: 0x0033,
  [State.OPERATION_ENABLED]: 0x0037,
  [State.QUICK_STOP]: 0x0017,  // quick stop bit 0 = active
  [State.FAULT_REACTION]: 0x001F,
  [State.FAULT]: 0x0018,
});
const kRemote = 0x0200;

// Controlword commands (CiA 402 table "device control commands"), checked in this order:
// the masks overlap, e.g. 0x0F is both "switch on" (bits 0-2) and "enable operation".
function command(cw) {
  if ((cw & 0x0082) === 0x0000) return 'disable_voltage';
  if ((cw & 0x0086) === 0x0002) return 'quick_stop';
  if ((cw & 0x0087) === 0x0006) return 'shutdown';
  if ((cw & 0x008F) === 0x0007) return 'switch_on';  // also "disable operation" when enabled
  if ((cw & 0x008F) === 0x000F) return 'enable_operation';  // also "switch on" from ready
  return 'none';  // bit 7 set with other bits: fault reset edge handled separately
}

// Modes of operation (0x6060, INTEGER8) this drive supports: 3 profile velocity, 9 cyclic
// synchronous velocity. Anything else is refused by keeping the previous 0x6061.
const kSupportedModes = Object.freeze([3, 9]);

class Drive402 {
  constructor({ timeConstantS = 0.05, maxAccelRadps2 = 40, quickStopDecelRadps2 = 80 } = {}) {
    this.state = State.NOT_READY;
    this.lastCw = 0;
    this.velocityRadps = 0;
    this.positionRad = 0;
    this.timeConstantS = timeConstantS;
    this.maxAccelRadps2 = maxAccelRadps2;
    this.quickStopDecelRadps2 = quickStopDecelRadps2;
  }

  statusword() { return kStatusBits[this.state] | kRemote; }

  // Power-on / NMT reset node: the application restarts (transition 0, then 1 automatically).
  reset() {
    this.state = State.SWITCH_ON_DISABLED;
    this.lastCw = 0;
    this.velocityRadps = 0;
  }

  // A fault of the drive itself (e.g. the master's heartbeat lost with 0x6007 = 1).
  fault() {
    if (this.state !== State.FAULT) this.state = State.FAULT_REACTION;
  }

  // One applied controlword: at most one transition, as a drive evaluates it once per cycle.
  apply(cw) {
    const rising = (cw & 0x0080) !== 0 && (this.lastCw & 0x0080) === 0;
    this.lastCw = cw;
    const c = command(cw);
    const s = this.state;
    switch (s) {
      case State.NOT_READY:
        this.state = State.SWITCH_ON_DISABLED;  // transition 1 (self-test done)
        break;
      case State.SWITCH_ON_DISABLED:
        if (c === 'shutdown') this.state = State.READY;  // 2
        break;
      case State.READY:
        if (c === 'switch_on' || c === 'enable_operation') this.state = State.SWITCHED_ON;  // 3
        else if (c === 'disable_voltage' || c === 'quick_stop') this.state = State.SWITCH_ON_DISABLED;  // 7
        break;
      case State.SWITCHED_ON:
        if (c === 'enable_operation') this.state = State.OPERATION_ENABLED;  // 4
        else if (c === 'shutdown') this.state = State.READY;  // 6
        else if (c === 'disable_voltage' || c === 'quick_stop') this.state = State.SWITCH_ON_DISABLED;  // 10
        break;
      case State.OPERATION_ENABLED:
        if (c === 'switch_on') this.state = State.SWITCHED_ON;  // 5 (disable operation)
        else if (c === 'shutdown') this.state = State.READY;  // 8
        else if (c === 'disable_voltage') this.state = State.SWITCH_ON_DISABLED;  // 9
        else if (c === 'quick_stop') this.state = State.QUICK_STOP;  // 11
        break;
      case State.QUICK_STOP:
        if (c === 'disable_voltage') this.state = State.SWITCH_ON_DISABLED;  // 12
        break;
      case State.FAULT:
        if (rising) this.state = State.SWITCH_ON_DISABLED;  // 15 (fault reset, 0 -> 1 of bit 7)
        break;
      default:
        break;  // fault reaction active: ends by itself in step()
    }
    return this.state !== s;
  }

  // Velocity loop over dtS towards targetRadps (only while operation is enabled): first-order
  // lag with an acceleration limit; quick stop and fault reaction ramp to zero and then end in
  // switch on disabled / fault.
  step(dtS, targetRadps) {
    let goal = 0;
    let accel = this.maxAccelRadps2;
    if (this.state === State.OPERATION_ENABLED) goal = targetRadps;
    if (this.state === State.QUICK_STOP || this.state === State.FAULT_REACTION)
      accel = this.quickStopDecelRadps2;
    const lag = this.timeConstantS > 0 ? Math.min(1, dtS / this.timeConstantS) : 1;
    let dv = (goal - this.velocityRadps) * lag;
    const maxDv = accel * dtS;
    if (dv > maxDv) dv = maxDv;
    if (dv < -maxDv) dv = -maxDv;
    this.velocityRadps += dv;
    if (goal === 0 && Math.abs(this.velocityRadps) < 1e-3) this.velocityRadps = 0;
    this.positionRad += this.velocityRadps * dtS;
    if (this.velocityRadps === 0) {
      if (this.state === State.QUICK_STOP) this.state = State.SWITCH_ON_DISABLED;  // 12
      if (this.state === State.FAULT_REACTION) this.state = State.FAULT;  // 14
    }
  }
}

// The state a statusword reports (CiA 402 table "statusword state bits"): the master's view.
function decodeStatusword(sw) {
  switch (sw & 0x4F) {
    case 0x00: return State.NOT_READY;
    case 0x40: return State.SWITCH_ON_DISABLED;
    case 0x0F: return State.FAULT_REACTION;
    case 0x08: return State.FAULT;
    default: break;
  }
  switch (sw & 0x6F) {
    case 0x21: return State.READY;
    case 0x23: return State.SWITCHED_ON;
    case 0x27: return State.OPERATION_ENABLED;
    case 0x07: return State.QUICK_STOP;
    default: return 'unknown';
  }
}

module.exports = { Drive402, State, command, decodeStatusword, kSupportedModes };
