// The DBC (hal/can/xdiffuser.dbc) against our encoder, through candied, an independent DBC
// parser and decoder: every frame xd_can_vectors encodes (every message kind, two vehicles,
// three heartbeat nodes) is looked up by its id in candied's parse of the DBC, and each of its
// signals decoded by candied must give the value the encoder was given (within half a
// resolution step), with no signal of the message left unchecked but the counter and CRC.
// candied 2.2.0 reads only the first digit of a two-digit DBC length (16 -> 1, 20 -> 2,
// 64 -> 6), so the length is compared with candied's signal layout instead: every signal ends
// within the frame our encoder sent, and the last one (the CRC) ends at its last byte.
// usage: node dbc_interop.js XD_CAN_VECTORS DBC_FILE   (candied on NODE_PATH)
'use strict';
const { execFileSync } = require('child_process');
const fs = require('fs');
const { Dbc, Can } = require('candied');

const [, , vectorsBin, dbcPath] = process.argv;
const database = new Dbc().load(fs.readFileSync(dbcPath, 'utf8'));
const can = new Can();
can.database = database;
const byId = new Map();
for (const msg of database.messages.values()) byId.set(msg.id, msg);

let failures = 0, checked = 0;
const fail = (what) => {
  failures++;
  console.log(`FAIL ${what}`);
};

const lines = execFileSync(vectorsBin, { encoding: 'utf8' }).trim().split('\n');
for (const line of lines) {
  const v = JSON.parse(line);
  const msg = byId.get(v.id);
  if (!msg) {
    fail(`id 0x${v.id.toString(16)}: not in the DBC`);
    continue;
  }
  let end = 0;
  for (const [name, signal] of msg.signals) {
    end = Math.max(end, signal.startBit + signal.length);
    if (signal.endian !== 'Intel') fail(`${msg.name}.${name}: not little-endian`);
    if (name === 'counter' || name === 'crc8' || name === 'crc16') continue;
    if (!(name in v.inputs)) {
      fail(`${msg.name}.${name}: a DBC signal the encoder had no input for`);
      continue;
    }
    const got = can.decodeSignal(v.payload, signal).value;
    const want = v.inputs[name];
    if (Math.abs(got - want) > signal.factor / 2 + 1e-9 * Math.abs(want)) {
      fail(`${msg.name}.${name}: candied decodes ${got}, the encoder was given ${want}`);
    }
    ++checked;
  }
  for (const name of Object.keys(v.inputs)) {
    if (!msg.signals.has(name)) fail(`${msg.name}: the encoder's ${name} is not a DBC signal`);
  }
  if (end !== v.len * 8) fail(`${msg.name}: DBC signals end at bit ${end}, the frame has ${v.len} bytes`);
}
console.log(`dbc interop: ${lines.length} frames, ${checked} signals decoded by candied, ${failures} failure(s)`);
process.exit(failures === 0 ? 0 : 1);
