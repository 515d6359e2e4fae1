// A client of the Foxglove WebSocket protocol, @foxglove/ws-protocol's FoxgloveClient (the
// reference implementation) over the `ws` package: connects to the scope server, takes its
// serverInfo and channels, subscribes to every channel and records for a while, then prints
// what it got as JSON: the channels (topic, schema), the messages per topic, their timestamps
// and decoded fields (CDR: 8-byte little-endian numbers after a 4-byte header), the statuses.
//   node foxglove_live.js URL SECONDS [--send TEXT]   (--send: a raw text message after subscribing)
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const [url, seconds, flag, extra] = process.argv.slice(2);
if (!url || !seconds) {
  console.error("usage: node foxglove_live.js URL SECONDS [--send TEXT]");
  process.exit(2);
}
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const out = { serverInfo: null, channels: {}, messages: {}, statuses: [], unadvertised: [],
              protocol: null, sent: false };
const bySubscription = new Map();
let nextSubscription = 0;

function fields(schema) {
  const f = [];
  for (const line of schema.split("\n")) {
    const m = line.match(/^(float64)\s+(\w+)(?:\s+#\s+\[(.*)\])?/);
    if (m) f.push({ name: m[2], unit: m[3] ?? "" });
  }
  return f;
}

client.on("open", () => { out.protocol = ws.protocol; });
client.on("serverInfo", (info) => { out.serverInfo = info; });
client.on("status", (s) => { out.statuses.push(s); });
client.on("error", (e) => { out.statuses.push({ level: "client-error", message: String(e) }); });
client.on("unadvertise", (ids) => { out.unadvertised.push(...ids); });
client.on("advertise", (channels) => {
  for (const c of channels) {
    out.channels[c.topic] = { id: c.id, schemaName: c.schemaName, encoding: c.encoding,
                              schemaEncoding: c.schemaEncoding, fields: fields(c.schema) };
    out.messages[c.topic] = { count: 0, timestamps: [], rows: [] };
    const id = client.subscribe(c.id);
    bySubscription.set(id, c.topic);
    nextSubscription = id + 1;
  }
  if (flag === "--send" && extra && !out.sent) {
    ws.send(extra);
    out.sent = true;
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const topic = bySubscription.get(subscriptionId);
  if (topic === undefined) {
    out.statuses.push({ level: "client-error", message: `a message for subscription ${subscriptionId}` });
    return;
  }
  const m = out.messages[topic];
  const n = out.channels[topic].fields.length;
  if (data.byteLength !== 4 + 8 * n) {
    out.statuses.push({ level: "client-error", message: `${topic}: ${data.byteLength} bytes for ${n} fields` });
    return;
  }
  m.count += 1;
  if (m.rows.length < 400) {
    m.timestamps.push(timestamp.toString());
    const row = [];
    for (let i = 0; i < n; ++i) row.push(data.getFloat64(4 + 8 * i, true));
    m.rows.push(row.map((v) => (Number.isFinite(v) ? v : String(v))));
  }
});
client.on("close", () => {});
setTimeout(() => {
  out.subscriptions = nextSubscription;
  // Synchronously: process.exit() would cut an asynchronous write to a pipe short.
  require("fs").writeSync(1, JSON.stringify(out));
  client.close();
  process.exit(0);
}, Number(seconds) * 1000);
