#!/usr/bin/env node
// Slow and idle clients against the relay (`serve`), with /health timed throughout: half the
// connections trickle a request's headers a byte a second (slowloris), half connect and send
// nothing, and one event stream is opened and never read. /health must keep answering.
//
//   node scripts/slow-clients.mjs --url http://127.0.0.1:8080 --connections 300 --seconds 30 [--out FILE]
//
// Node 20, no dependencies. Exits 1 when /health failed or took over 100 ms at p95.

import net from "node:net";
import { writeFile } from "node:fs/promises";
import { parseArgs } from "node:util";

const { values } = parseArgs({ options: { url: { type: "string", default: "http://127.0.0.1:8080" }, connections: { type: "string", default: "300" }, seconds: { type: "string", default: "30" }, out: { type: "string" } } });
const url = new URL(values.url);
if (!["127.0.0.1", "localhost"].includes(url.hostname)) throw new Error(`--url must be a loopback address, not ${url.hostname}`);
const connections = Number(values.connections);
const seconds = Number(values.seconds);
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

const sockets = [];
let closedByServer = 0;
for (let i = 0; i < connections; i++) {
  const socket = net.connect(Number(url.port), url.hostname);
  socket.on("error", () => {});
  socket.on("close", () => closedByServer++);
  socket.on("data", () => {});
  sockets.push({ socket, trickle: i % 2 === 0 ? Buffer.from(`GET /health HTTP/1.1\r\nHost: ${url.host}\r\nX-Padding: ${"x".repeat(200)}\r\n`) : null, sent: 0 });
}

// An event stream that is never read: its session's pushes pile up in the socket, not the server.
const created = await fetch(new URL("/api/sessions", url), { method: "POST", headers: { "content-type": "application/json" }, body: "{}" }).then((r) => r.json());
const unread = net.connect(Number(url.port), url.hostname);
unread.on("error", () => {});
unread.write(`GET ${created.events} HTTP/1.1\r\nHost: ${url.host}\r\nAccept: text/event-stream\r\n\r\n`);
unread.pause();
const pushBody = JSON.stringify({ messageId: 1, deviceId: "slow-test", payload: Array.from({ length: 100 }, (_, i) => ({ name: "wristmotion", time: 1e18 + i, values: { accelerationX: 0 } })) });

const healthMs = [];
let healthFailures = 0;
const until = Date.now() + seconds * 1000;
while (Date.now() < until) {
  for (const client of sockets) {
    if (client.trickle && client.sent < client.trickle.length && !client.socket.destroyed) client.socket.write(client.trickle.subarray(client.sent, ++client.sent));
  }
  for (let i = 0; i < 5; i++) {
    const started = performance.now();
    try {
      const reply = await fetch(new URL("/health", url), { signal: AbortSignal.timeout(2000) });
      await reply.text();
      if (!reply.ok) healthFailures++;
      healthMs.push(performance.now() - started);
    } catch {
      healthFailures++;
    }
    await fetch(new URL(created.push, url), { method: "POST", headers: { "content-type": "application/json" }, body: pushBody }).then((r) => r.text()).catch(() => {});
    await sleep(200);
  }
}
const sorted = [...healthMs].sort((a, b) => a - b);
const at = (q) => (sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))] : null);
const summary = { connections, seconds, closed_by_server: closedByServer, health_requests: healthMs.length + healthFailures, health_failures: healthFailures, health_ms_p50: at(0.5), health_ms_p95: at(0.95), health_ms_max: sorted.at(-1) ?? null };
for (const { socket } of sockets) socket.destroy();
unread.destroy();
console.log(JSON.stringify(summary, null, 1));
if (values.out) await writeFile(values.out, JSON.stringify(summary, null, 1) + "\n");
process.exit(healthFailures === 0 && summary.health_ms_p95 !== null && summary.health_ms_p95 < 100 ? 0 : 1);
