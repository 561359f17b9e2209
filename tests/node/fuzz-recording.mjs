#!/usr/bin/env node
// Fuzzes the page's Sensor Logger reader (www/recording.js): mutants of an export's CSVs through
// sensorLoggerStreams must give streams of finite samples or throw an Error with a message, each
// within a second; no other outcome. The page's modules are loaded as the browser would (ES
// modules, fflate from www/vendor, which scripts/build-www puts there).
//
//   node tests/node/fuzz-recording.mjs [--cases 300] [--seed 7] [--out FILE]
//
// Exit status 1 on any finding. Node 20, no dependencies.

import { writeFileSync } from "node:fs";
import { register } from "node:module";
import { parseArgs } from "node:util";

const { values: args } = parseArgs({ options: { cases: { type: "string", default: "300" }, seed: { type: "string", default: "7" }, out: { type: "string" } } });
const hooks = `
const vendor = ${JSON.stringify(new URL("../../www/vendor/fflate/browser.js", import.meta.url).href)};
export async function resolve(specifier, context, next) {
  return specifier === "fflate" ? { url: vendor, shortCircuit: true } : next(specifier, context);
}
export async function load(url, context, next) {
  return url.includes("/www/") ? { ...(await next(url, { ...context, format: "module" })), format: "module", shortCircuit: true } : next(url, context);
}`;
register(`data:text/javascript,${encodeURIComponent(hooks)}`);
const { sensorLoggerStreams } = await import("../../www/recording.js");
const { OrientationFilter } = await import("../../pkg/node.js");

let state = Number(args.seed) >>> 0;
const random = () => {
  state = (state + 0x6d2b79f5) >>> 0;
  let t = Math.imul(state ^ (state >>> 15), state | 1);
  t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
  return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
};
const pick = (items) => items[Math.floor(random() * items.length)];

// A small export: 2 s at 100 Hz of the phone (Accelerometer + Orientation) and the watch.
const rows = (header, row) => [header, ...Array.from({ length: 200 }, (_, i) => row(1_722_000_000_000_000_000 + i * 10_000_000, i))].join("\n");
const seed = {
  "Accelerometer.csv": rows("time,seconds_elapsed,z,y,x", (t, i) => `${t},${i / 100},0.01,0.02,0.03`),
  "Orientation.csv": rows("time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw", (t, i) => `${t},${i / 100},0,0,0,1,0,0,0`),
  "WristMotion.csv": rows("time,seconds_elapsed,accelerationX,accelerationY,accelerationZ,quaternionW,quaternionX,quaternionY,quaternionZ", (t, i) => `${t},${i / 100},0.1,0,0,1,0,0,0`),
};
const EXTREMES = ["", "NaN", "-1", "1e308", "-1e308", "Infinity", "18446744073709551616", "0x10", "1,2", "\"", "__proto__", "constructor"];
function mutate(text) {
  let out = text;
  for (let k = 0; k < 1 + Math.floor(random() * 4); k++) {
    const at = Math.floor(random() * (out.length + 1));
    switch (Math.floor(random() * 6)) {
      case 0: out = out.slice(0, at); break;
      case 1: out = out.slice(0, at) + pick(EXTREMES) + out.slice(at + Math.floor(random() * 20)); break;
      case 2: out = out.slice(0, at) + out.slice(at, at + 200).repeat(1 + Math.floor(random() * 100)) + out.slice(at); break;
      case 3: out = out.slice(0, at) + pick([",", "\n", "\r\n", ",,,,", "\n\n"]) + out.slice(at); break;
      case 4: out = out.replace(/^[^\n]*/, (header) => header.split(",").map((h) => (random() < 0.2 ? pick(EXTREMES) : h)).join(",")); break;
      default: out = out.slice(0, at) + String.fromCharCode(Math.floor(random() * 128)) + out.slice(at + 1);
    }
  }
  return out;
}

const figures = { cases: 0, streams: 0, refused: 0, slowest_ms: 0, findings: [] };
for (let c = 0; c < Number(args.cases); c++) {
  const files = {};
  for (const [name, text] of Object.entries(seed)) if (random() < 0.9) files[random() < 0.05 ? pick(["accelerometer.CSV", "x/Orientation.csv", "WristMotion.txt"]) : name] = random() < 0.6 ? mutate(text) : text;
  figures.cases++;
  const started = performance.now();
  try {
    const streams = sensorLoggerStreams(files, OrientationFilter);
    const bad = streams.some((s) => s.rows.some((r) => !Number.isFinite(r.t) || !r.acc.every(Number.isFinite) || !r.ori.every(Number.isFinite)));
    if (bad) figures.findings.push({ case: c, finding: "a non-finite sample in the streams" });
    figures.streams += streams.length;
  } catch (error) {
    if (error instanceof Error && error.message) figures.refused++;
    else figures.findings.push({ case: c, finding: `threw ${String(error)}` });
  }
  const ms = performance.now() - started;
  figures.slowest_ms = Math.max(figures.slowest_ms, ms);
  if (ms > 1000) figures.findings.push({ case: c, finding: `took ${ms.toFixed(0)} ms` });
}
console.log(JSON.stringify(figures, null, 1));
if (args.out) writeFileSync(args.out, JSON.stringify(figures, null, 1) + "\n");
process.exit(figures.findings.length === 0 ? 0 : 1);
