// The wasm half of `bench capture`: times the packed module's MotionCapture (its embedded
// weights) in Node on the fixture window, with and without test-time optimisation, and prints one
// JSON object on stdout. Usage: node scripts/bench-wasm.mjs <runs> <optimised runs> <iterations>
import fs from "node:fs";
import zlib from "node:zlib";
import { fixtureCapture } from "./fixture-capture.mjs";

const pkg = new URL("../pkg/", import.meta.url);
const [runs, optimisedRuns, iterations] = process.argv.slice(2).map(Number);

let peakRss = 0;
function time(count, budget) {
  const samples = [];
  for (let i = 0; i < count + 3; i++) {
    const started = performance.now();
    capture(budget);
    if (i >= 3) samples.push(performance.now() - started);
    peakRss = Math.max(peakRss, process.memoryUsage().rss);
  }
  return samples;
}

const capture = fixtureCapture();
const plain = time(runs, 0);
const optimised = time(optimisedRuns, iterations);
// What an install downloads: the files package.json lists (the wasm holds the weights).
const { files } = JSON.parse(fs.readFileSync(new URL("package.json", pkg), "utf8"));
const contents = files.map((name) => fs.readFileSync(new URL(name, pkg)));
const wasm = fs.readFileSync(new URL("ego4o_bg.wasm", pkg));
console.log(JSON.stringify({
  window_ms: plain,
  window_optim_ms: optimised,
  peak_rss_bytes: peakRss,
  package_bytes: contents.reduce((sum, bytes) => sum + bytes.length, 0),
  package_bytes_gzip: contents.reduce((sum, bytes) => sum + zlib.gzipSync(bytes, { level: 9 }).length, 0),
  wasm_bytes: wasm.length,
  node: process.version,
}));
