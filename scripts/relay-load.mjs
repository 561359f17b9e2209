#!/usr/bin/env node
// Load test of the relay (`serve`): each session posts Sensor Logger "HTTP Push" messages of
// wristmotion samples and reads them back from its event stream; counts lost, reordered and
// duplicated samples, post latency and, given --pid, the server's peak resident memory.
//
//   node scripts/relay-load.mjs --url http://127.0.0.1:8080 --sessions 20 --seconds 60 --rate 100 \
//     --batch 10 [--pid <server pid>] [--out reports/relay.json]
//
// Node 20, no dependencies. Prints the figures as JSON (and writes them to --out); exits 1 when a
// sample was lost, reordered or duplicated, 2 when the test could not run.

import { mkdir, readFile, writeFile } from 'node:fs/promises';
import { dirname } from 'node:path';
import { parseArgs } from 'node:util';

const DRAIN_MS = 2000;
const RSS_EVERY_MS = 1000;

function options() {
  const { values } = parseArgs({
    options: {
      url: { type: 'string', default: 'http://127.0.0.1:8080' },
      sessions: { type: 'string', default: '20' },
      seconds: { type: 'string', default: '60' },
      rate: { type: 'string', default: '100' },
      batch: { type: 'string', default: '10' },
      pid: { type: 'string' },
      out: { type: 'string' },
    },
  });
  const positive = (name) => {
    const number = Number(values[name]);
    if (!(number > 0)) throw new Error(`--${name} must be a positive number, not ${values[name]}`);
    return number;
  };
  const url = new URL(values.url);
  // Load only ever goes to a server on this machine.
  if (!['127.0.0.1', 'localhost', '[::1]'].includes(url.hostname) && !url.hostname.startsWith('127.')) {
    throw new Error(`--url must be a loopback address, not ${url.hostname}`);
  }
  return {
    url: url.origin,
    sessions: Math.round(positive('sessions')),
    seconds: positive('seconds'),
    rate: positive('rate'),
    batch: Math.round(positive('batch')),
    pid: values.pid,
    out: values.out,
  };
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, Math.max(0, ms)));

// One wristmotion sample of a slow synthetic wrist swing; `counter` is the sample's number.
function wristmotion(counter, rate) {
  const phase = (2 * Math.PI * counter) / rate;
  const half = 0.3 * Math.sin(phase);
  return {
    accelerationX: 0.2 * Math.sin(phase), accelerationY: 0.1 * Math.cos(phase), accelerationZ: 0.05,
    gravityX: 0, gravityY: -0.98 * Math.cos(half), gravityZ: -0.98 * Math.sin(half),
    quaternionW: Math.cos(half / 2), quaternionX: Math.sin(half / 2), quaternionY: 0, quaternionZ: 0,
    rotationRateX: 0.3 * Math.cos(phase), rotationRateY: 0, rotationRateZ: 0,
  };
}

// Message `messageId` carries samples messageId*batch .. +batch-1, `periodNs` apart from `startNs`.
function sensorLoggerMessage(session, messageId, run, startNs) {
  const periodNs = 1e9 / run.rate;
  const payload = [];
  for (let index = 0; index < run.batch; index++) {
    const counter = messageId * run.batch + index;
    // Whole nanoseconds; JSON.stringify writes these doubles (~1.7e18) as integer literals.
    payload.push({ name: 'wristmotion', time: startNs + Math.round(counter * periodNs), values: wristmotion(counter, run.rate) });
  }
  return JSON.stringify({ messageId, sessionId: `load-${session}`, deviceId: `watch-${session}`, payload });
}

// Calls `onEvent({type, id, data})` for each server-sent event of a fetch body (the server ends
// lines with "\n"). Resolves when the stream ends or is aborted: to null, or to the error that
// broke it (the server went away, say), which never rejects while the posts go on.
async function readEvents(body, onEvent) {
  const decoder = new TextDecoder();
  let unread = '';
  try {
    for await (const chunk of body) {
      unread += decoder.decode(chunk, { stream: true });
      let end;
      while ((end = unread.indexOf('\n\n')) >= 0) {
        const event = { type: 'message', id: null, data: [] };
        for (const line of unread.slice(0, end).split('\n')) {
          if (line.startsWith(':')) continue; // keep-alive comment
          const colon = line.indexOf(':');
          const field = colon < 0 ? line : line.slice(0, colon);
          const value = colon < 0 ? '' : line.slice(colon + 1).replace(/^ /, '');
          if (field === 'data') event.data.push(value);
          else if (field === 'event') event.type = value;
          else if (field === 'id') event.id = value;
        }
        unread = unread.slice(end + 2);
        if (event.data.length > 0) onEvent({ ...event, data: event.data.join('\n') });
      }
    }
  } catch (error) {
    return error.name === 'AbortError' ? null : error;
  }
  return null;
}

// What one session saw. A sample's counter is its message's messageId * batch + its index there.
class Tally {
  constructor(batch) {
    this.batch = batch;
  }

  sent = 0;
  received = new Set();
  highest = -1;
  lastTimeNs = -Infinity;
  reordered = 0;
  duplicated = 0;
  lagged = 0;
  postErrors = 0;
  latenciesMs = [];

  receive(message) {
    message.payload.forEach((entry, index) => {
      const counter = message.messageId * this.batch + index;
      if (this.received.has(counter)) this.duplicated++;
      else if (counter < this.highest || entry.time <= this.lastTimeNs) this.reordered++;
      this.received.add(counter);
      this.highest = Math.max(this.highest, counter);
      this.lastTimeNs = Math.max(this.lastTimeNs, entry.time);
    });
  }
}

async function runSession(session, run, startAt, startNs) {
  const tally = new Tally(run.batch);
  const created = await fetch(`${run.url}/api/sessions`, { method: 'POST', headers: { 'content-type': 'application/json' }, body: '{}' });
  if (created.status !== 201) throw new Error(`POST /api/sessions: ${created.status} ${await created.text()}`);
  const urls = await created.json();

  const stream = new AbortController();
  const events = await fetch(`${run.url}${urls.events}`, { headers: { accept: 'text/event-stream' }, signal: stream.signal });
  if (events.status !== 200) throw new Error(`GET ${urls.events}: ${events.status} ${await events.text()}`);
  // The response head means the server has subscribed: nothing posted from here on can be missed.
  const reading = readEvents(events.body, (event) => {
    if (event.type === 'lagged') tally.lagged++;
    else tally.receive(JSON.parse(event.data));
  });

  const intervalMs = (1000 * run.batch) / run.rate;
  // Sessions are spread over one interval so their posts do not all land at once.
  const firstAt = startAt + (intervalMs * session) / run.sessions;
  const endAt = startAt + run.seconds * 1000;
  for (let messageId = 0; firstAt + messageId * intervalMs < endAt; messageId++) {
    await sleep(firstAt + messageId * intervalMs - performance.now());
    const body = sensorLoggerMessage(session, messageId, run, startNs);
    const postedAt = performance.now();
    try {
      const reply = await fetch(`${run.url}${urls.push}`, { method: 'POST', headers: { 'content-type': 'application/json' }, body });
      const text = await reply.text();
      if (reply.status !== 200) {
        tally.postErrors++;
        if (tally.postErrors === 1) console.error(`session ${session}: push ${messageId}: ${reply.status} ${text}`);
      }
    } catch (error) {
      tally.postErrors++;
      if (tally.postErrors === 1) console.error(`session ${session}: push ${messageId}: ${error.message}`);
    }
    tally.latenciesMs.push(performance.now() - postedAt);
    tally.sent += run.batch;
  }
  return { tally, stream, reading };
}

// Samples VmRSS of `pid` every second until stopped; the peak is the larger of the highest sample
// and the kernel's own high-water mark, VmHWM.
function watchMemory(pid) {
  const samples = [];
  const read = async () => {
    const status = await readFile(`/proc/${pid}/status`, 'utf8');
    const kib = (field) => Number(status.match(new RegExp(`^${field}:\\s+(\\d+) kB`, 'm'))?.[1] ?? NaN) * 1024;
    return { rss: kib('VmRSS'), hwm: kib('VmHWM') };
  };
  let hwm = 0;
  const timer = setInterval(async () => {
    try {
      const memory = await read();
      samples.push(memory.rss);
      hwm = Math.max(hwm, memory.hwm);
    } catch {
      // The server may have exited; the figures so far stand.
    }
  }, RSS_EVERY_MS);
  return async () => {
    clearInterval(timer);
    try {
      hwm = Math.max(hwm, (await read()).hwm);
    } catch {}
    return { peak: Math.max(hwm, ...samples), samples };
  };
}

function percentile(sorted, fraction) {
  if (sorted.length === 0) return null;
  return sorted[Math.min(sorted.length - 1, Math.ceil(fraction * sorted.length) - 1)];
}

async function main() {
  const run = options();
  const stopWatching = run.pid ? watchMemory(run.pid) : null;
  const startNs = Date.now() * 1e6;
  const startAt = performance.now() + 500; // time to create every session and open its stream
  const sessions = await Promise.all(Array.from({ length: run.sessions }, (_, session) => runSession(session, run, startAt, startNs)));

  const drainEnd = performance.now() + DRAIN_MS;
  while (performance.now() < drainEnd && sessions.some(({ tally }) => tally.received.size < tally.sent)) await sleep(20);
  for (const { stream } of sessions) stream.abort();
  const streamErrors = (await Promise.all(sessions.map(({ reading }) => reading))).filter(Boolean);
  if (streamErrors.length > 0) console.error(`${streamErrors.length} event streams broke, the first: ${streamErrors[0].message}`);
  const memory = stopWatching ? await stopWatching() : null;

  const tallies = sessions.map(({ tally }) => tally);
  const total = (field) => tallies.reduce((sum, tally) => sum + field(tally), 0);
  const latencies = tallies.flatMap((tally) => tally.latenciesMs).sort((a, b) => a - b);
  const round = (ms) => (ms === null ? null : Math.round(ms * 1000) / 1000);
  const report = {
    sessions: run.sessions,
    seconds: run.seconds,
    rate_hz: run.rate,
    batch: run.batch,
    sent: total((tally) => tally.sent),
    received: total((tally) => tally.received.size),
    lost: total((tally) => tally.sent - tally.received.size),
    reordered: total((tally) => tally.reordered),
    duplicated: total((tally) => tally.duplicated),
    lagged_events: total((tally) => tally.lagged),
    post_errors: total((tally) => tally.postErrors),
    stream_errors: streamErrors.length,
    peak_rss_bytes: memory ? memory.peak : null,
    rss_bytes_over_time: memory ? memory.samples : null,
    post_ms_median: round(percentile(latencies, 0.5)),
    post_ms_p95: round(percentile(latencies, 0.95)),
  };
  const text = JSON.stringify(report, null, 2);
  console.log(text);
  if (run.out) {
    await mkdir(dirname(run.out), { recursive: true });
    await writeFile(run.out, `${text}\n`);
  }
  process.exitCode = report.lost > 0 || report.reordered > 0 || report.duplicated > 0 ? 1 : 0;
}

main().catch((error) => {
  console.error(`relay-load: ${error.message}`);
  process.exit(2); // without waiting for the other sessions' posts
});
