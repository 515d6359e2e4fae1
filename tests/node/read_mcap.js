// Reads an MCAP recording of the rig with @mcap/core (the reference TypeScript reader) and
// prints what it holds as JSON: each channel's topic, schema and fields (with the units of the
// ros2msg definition), every message's fields decoded from CDR, the attachments and metadata.
// The CDR decoding is the few lines below: every field of the rig's messages is an 8-byte
// little-endian number after the 4-byte encapsulation header.
//   node read_mcap.js FILE            the indexed reader (a complete file)
//   node read_mcap.js --stream FILE   the stream reader, record by record (a killed run's file)
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { decompress } = require("fzstd");

const decompressHandlers = {
  zstd: (data, size) => decompress(data, new Uint8Array(Number(size))),
};

function fieldsOf(schema) {
  const text = new TextDecoder().decode(schema.data);
  const fields = [];
  for (const line of text.split("\n")) {
    const m = line.match(/^(float64|int64|uint64)\s+(\w+)(?:\s+#\s+\[(.*)\])?/);
    if (m) fields.push({ type: m[1], name: m[2], unit: m[3] ?? "" });
  }
  return fields;
}

function decodeCdr(data, fields) {
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  if (view.getUint8(1) !== 1) throw new Error("not little-endian CDR");
  return fields.map((f, i) => {
    const at = 4 + 8 * i;
    if (f.type === "float64") {
      const v = view.getFloat64(at, true);
      if (Number.isFinite(v)) return v;
      // JSON has no NaN or infinity: as the CSV prints them, with the sign bit
      const negative = (view.getUint8(at + 7) & 0x80) !== 0;
      return (negative ? "-" : "") + (Number.isNaN(v) ? "nan" : "inf");
    }
    const v = f.type === "int64" ? view.getBigInt64(at, true) : view.getBigUint64(at, true);
    return v.toString();  // exact: JSON has no 64-bit integers
  });
}

class Collector {
  constructor() {
    this.schemas = new Map();
    this.channels = new Map();
    this.out = { channels: {}, attachments: {}, metadata: {}, messages: 0, events: [] };
  }
  schema(s) { this.schemas.set(s.id, s); }
  channel(c) {
    if (this.channels.has(c.id)) return;
    const s = this.schemas.get(c.schemaId);
    const entry = { topic: c.topic, encoding: c.messageEncoding, schema: s.name,
                    schemaEncoding: s.encoding, fields: c.messageEncoding === "cdr" ? fieldsOf(s) : [],
                    logTimes: [], rows: [] };
    this.channels.set(c.id, entry);
    this.out.channels[c.topic] = entry;
  }
  message(m) {
    const c = this.channels.get(m.channelId);
    if (!c) throw new Error(`a message on channel ${m.channelId}, which has no channel record`);
    this.out.messages += 1;
    c.logTimes.push(m.logTime.toString());
    if (c.encoding === "json") {
      this.out.events.push(JSON.parse(new TextDecoder().decode(m.data)));
    } else {
      c.rows.push(decodeCdr(m.data, c.fields));
    }
  }
  attachment(a) { this.out.attachments[a.name] = new TextDecoder().decode(a.data); }
  metadata(m) { this.out.metadata[m.name] = Object.fromEntries(m.metadata); }
}

async function indexed(path) {
  const fd = await fs.promises.open(path, "r");
  const size = BigInt((await fd.stat()).size);
  const readable = {
    size: async () => size,
    read: async (offset, length) => {
      const buf = new Uint8Array(Number(length));
      await fd.read(buf, 0, Number(length), Number(offset));
      return buf;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const c = new Collector();
  for (const s of reader.schemasById.values()) c.schema(s);
  for (const ch of [...reader.channelsById.values()].sort((a, b) => a.id - b.id)) c.channel(ch);
  for await (const m of reader.readMessages()) c.message(m);
  for await (const a of reader.readAttachments()) c.attachment(a);
  for await (const m of reader.readMetadata()) c.metadata(m);
  c.out.statistics = { messageCount: reader.statistics?.messageCount.toString(),
                       chunkCount: reader.statistics?.chunkCount };
  c.out.chunks = reader.chunkIndexes.length;
  await fd.close();
  return c.out;
}

function streamed(path) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(fs.readFileSync(path));
  const c = new Collector();
  let chunks = 0;
  for (let r; (r = reader.nextRecord()) !== undefined;) {
    if (r.type === "Schema") c.schema(r);
    else if (r.type === "Channel") c.channel(r);
    else if (r.type === "Message") c.message(r);
    else if (r.type === "Attachment") c.attachment(r);
    else if (r.type === "Metadata") c.metadata(r);
    else if (r.type === "Chunk") chunks += 1;
  }
  c.out.complete = reader.done();
  c.out.bytesLeftOver = reader.bytesRemaining();
  return c.out;
}

async function main() {
  const args = process.argv.slice(2);
  const stream = args[0] === "--stream";
  const path = stream ? args[1] : args[0];
  if (!path) {
    console.error("usage: node read_mcap.js [--stream] FILE");
    process.exit(2);
  }
  const out = stream ? streamed(path) : await indexed(path);
  process.stdout.write(JSON.stringify(out));
}

main().catch((e) => {
  console.error(`read_mcap.js: ${e.message}`);
  process.exit(1);
});
