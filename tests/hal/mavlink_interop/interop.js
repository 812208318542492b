// The MAVLink wire check: our codec (xd_mavlink_vectors) against node-mavlink + mavlink-mappings,
// an independent implementation generated from common.xml.
//   1. our message table: payload length and CRC_EXTRA equal mavlink-mappings' PAYLOAD_LENGTH and
//      MAGIC_NUMBER, and CRC_EXTRA recomputed from the field list by mavlink-mappings-gen's
//      calculateCrcExtra (so the table cannot be right by copying a wrong number);
//   2. ours -> node: every frame we encode passes node-mavlink's splitter (CRC with CRC_EXTRA),
//      its header, fields and (signed frames) link id, timestamp and signature check out;
//   3. node -> ours: node-mavlink encodes random, truncated, zero and signed frames of every
//      message; `xd_mavlink_vectors check` parses them and compares every field.
// usage: node interop.js XD_MAVLINK_VECTORS WORK_DIR   (node-mavlink on NODE_PATH)
'use strict';
const { execFileSync } = require('child_process');
const fs = require('fs');
const path = require('path');
const mav = require('node-mavlink');
const { calculateCrcExtra } = require('mavlink-mappings-gen/dist/generator/utils');

const [, , vectorsBin, workDir] = process.argv;
const REGISTRY = { ...mav.minimal.REGISTRY, ...mav.common.REGISTRY };
const KEY = mav.MavLinkPacketSignature.key('xdiffuser interop key');
let failures = 0;
const fail = (what) => {
  failures++;
  console.log(`FAIL ${what}`);
};

function run(args) {
  return JSON.parse(execFileSync(vectorsBin, args, { encoding: 'utf8' }));
}

// 1. the table
const specs = run(['specs']);
for (const s of specs) {
  const clazz = REGISTRY[s.id];
  if (!clazz) {
    fail(`${s.name}: id ${s.id} not in mavlink-mappings`);
    continue;
  }
  const fields = clazz.FIELDS.map((f) => ({
    extension: f.extension,
    itemType: f.type.replace('[]', ''),
    fieldSize: f.size,
    arrayLength: f.length,
    source: { type: f.type.replace('[]', ''), name: f.source },
  }));
  const recomputed = calculateCrcExtra(clazz.MSG_NAME, fields);
  const ok = clazz.MSG_NAME === s.name && clazz.PAYLOAD_LENGTH === s.length && clazz.MAGIC_NUMBER === s.crc_extra &&
    recomputed === s.crc_extra;
  console.log(`${ok ? 'ok  ' : 'FAIL'} spec ${s.name}: length ${s.length} (mappings ${clazz.PAYLOAD_LENGTH}), ` +
    `crc_extra ${s.crc_extra} (mappings ${clazz.MAGIC_NUMBER}, recomputed ${recomputed})`);
  if (!ok) failures++;
}

function same(field, expected, actual) {
  if (field.type === 'float') return Math.fround(expected) === actual;
  return expected === actual;
}

// Splits and parses one buffer with node-mavlink's own streams.
function nodeDecode(buffer) {
  return new Promise((resolve) => {
    const splitter = new mav.MavLinkPacketSplitter();
    const parser = new mav.MavLinkPacketParser();
    const packets = [];
    splitter.pipe(parser);
    parser.on('data', (p) => packets.push(p));
    parser.on('end', () => resolve({ packets, valid: splitter.validPackages, invalid: splitter.invalidPackages }));
    splitter.end(buffer);
  });
}

async function oursToNode() {
  const vectors = run(['emit']);
  for (const v of vectors) {
    const buffer = Buffer.from(v.hex, 'hex');
    const { packets, valid, invalid } = await nodeDecode(buffer);
    const problems = [];
    if (valid !== 1 || invalid !== 0 || packets.length !== 1) {
      problems.push(`splitter: ${valid} valid, ${invalid} invalid (CRC) packets`);
    } else {
      const p = packets[0];
      const h = p.header;
      if (h.msgid !== v.id || h.seq !== v.seq || h.sysid !== v.sysid || h.compid !== v.compid) problems.push('header');
      if (!!(h.incompatibilityFlags & mav.MavLinkProtocolV2.IFLAG_SIGNED) !== v.signed) problems.push('signed flag');
      const clazz = REGISTRY[v.id];
      const data = p.protocol.data(p.payload, clazz);
      for (const field of clazz.FIELDS) {
        if (!(field.source in v.fields)) problems.push(`we sent no ${field.source}`);
        else if (!same(field, v.fields[field.source], data[field.name])) {
          problems.push(`${field.source}: ours ${v.fields[field.source]} node ${data[field.name]}`);
        }
      }
      if (v.signed) {
        if (!p.signature || !p.signature.matches(KEY)) problems.push('signature does not match the key');
        else if (p.signature.linkId !== v.link_id || p.signature.timestamp !== v.timestamp) {
          problems.push(`signature link ${p.signature.linkId} ts ${p.signature.timestamp}`);
        }
        // and a wrong key must not match
        if (p.signature && p.signature.matches(mav.MavLinkPacketSignature.key('another key'))) problems.push('any key matches');
      }
    }
    console.log(`${problems.length ? 'FAIL' : 'ok  '} ours->node ${v.name} (${buffer.length} bytes, len ${buffer[1]})` +
      (problems.length ? ': ' + problems.join('; ') : ''));
    if (problems.length) failures++;
  }
  return vectors.length;
}

// A small deterministic PRNG, so that a failure repeats.
let seed = 0x2545f491;
function rand() {
  seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0;
  return seed / 4294967296;
}
function randomValue(field) {
  const t = field.type;
  if (t === 'float') return Math.fround((rand() - 0.5) * 200);
  if (t === 'uint8_t' || t === 'uint8_t_mavlink_version') return Math.floor(rand() * 256);
  if (t === 'uint16_t') return Math.floor(rand() * 65536);
  if (t === 'uint32_t') return Math.floor(rand() * 4294967296);
  if (t === 'int32_t') return Math.floor(rand() * 4294967296) - 2147483648;
  if (t === 'char[]') {
    let s = '';
    const n = 1 + Math.floor(rand() * field.length);
    for (let i = 0; i < n; i++) s += String.fromCharCode(32 + Math.floor(rand() * 95));
    return s;
  }
  throw new Error(`no generator for ${t}`);
}
function zeroValue(field) {
  return field.type === 'char[]' ? '' : 0;
}

function nodeToOurs() {
  const out = [];
  let seq = 0;
  let timestampMs = Date.UTC(2026, 0, 1);
  for (const s of specs) {
    const clazz = REGISTRY[s.id];
    const cases = [
      ['random', false, (f) => randomValue(f)],
      ['random_signed', true, (f) => randomValue(f)],
      ['first_field_only', false, (f, i) => (i === 0 ? randomValue(f) : zeroValue(f))],
      ['zero', false, (f) => zeroValue(f)],
    ];
    for (const [label, signed, value] of cases) {
      const msg = new clazz();
      const fields = {};
      clazz.FIELDS.forEach((f, i) => {
        msg[f.name] = value(f, i);
        fields[f.source] = msg[f.name];
      });
      const sysid = signed ? 1 : 200;
      const compid = signed ? 1 : 190;
      // node-mavlink's sign() appends the signature but leaves incompat_flags as the protocol
      // object has them: the signed flag is set here, through the constructor, before serialize()
      // computes the CRC over the header (a flag set afterwards would break the CRC).
      const protocol = new mav.MavLinkProtocolV2(sysid, compid, signed ? mav.MavLinkProtocolV2.IFLAG_SIGNED : 0);
      let buffer = protocol.serialize(msg, seq);
      const entry = { name: `${s.name}_${label}`, id: s.id, signed, sysid, compid, seq, fields };
      if (signed) {
        buffer = protocol.sign(buffer, 9, KEY, timestampMs);
        const sig = new mav.MavLinkPacketSignature(buffer);
        entry.link_id = sig.linkId;
        entry.timestamp = sig.timestamp;
        timestampMs += 1000;
      }
      entry.hex = buffer.toString('hex');
      out.push(entry);
      seq = (seq + 1) & 255;
    }
  }
  const file = path.join(workDir, 'node_frames.json');
  fs.writeFileSync(file, JSON.stringify(out, null, 1));
  try {
    process.stdout.write(execFileSync(vectorsBin, ['check', file], { encoding: 'utf8' }));
  } catch (e) {
    process.stdout.write(e.stdout || '');
    fail('node->ours: xd_mavlink_vectors check reported differences');
  }
  return out.length;
}

(async () => {
  const ours = await oursToNode();
  const theirs = nodeToOurs();
  console.log(`mavlink interop: ${specs.length} messages, ${ours} frames ours->node, ${theirs} frames node->ours, ` +
    `${failures} failure(s)`);
  process.exit(failures === 0 ? 0 : 1);
})();
