// The wasm half of `bench capture`: times MotionCapture.captureWindow in Node on the fixture
// window, with and without test-time optimisation, and prints one JSON object on stdout.
// Usage: node scripts/bench-wasm.cjs <runs> <optimised runs> <iterations>
const fs = require("fs");
const zlib = require("zlib");
const path = require("path");

const root = path.join(__dirname, "..");
const [runs, optimisedRuns, iterations] = process.argv.slice(2).map(Number);
const { MotionCapture } = require(path.join(root, "pkg/node/ego4o.js"));
const encoder = fs.readFileSync(path.join(root, "weights/encoder-cpu.bin"));
const prior = fs.readFileSync(path.join(root, "weights/vqvae-part_aware-cpu.bin"));
const fixture = JSON.parse(fs.readFileSync(path.join(root, "tests/fixtures/capture-reference.json"), "utf8"));
const acceleration = Float32Array.from(fixture.acceleration);
const orientation = Float32Array.from(fixture.orientation);

let peakRss = 0;
function time(count, budget) {
  const samples = [];
  for (let i = 0; i < count + 3; i++) {
    const started = performance.now();
    capture.captureWindow(fixture.slots, acceleration, orientation, budget);
    if (i >= 3) samples.push(performance.now() - started);
    peakRss = Math.max(peakRss, process.memoryUsage().rss);
  }
  return samples;
}

const capture = new MotionCapture(encoder, prior);
const plain = time(runs, 0);
const optimised = time(optimisedRuns, iterations);
const wasm = fs.readFileSync(path.join(root, "pkg/node/ego4o_bg.wasm"));
const gzip = (bytes) => zlib.gzipSync(bytes, { level: 9 }).length;
console.log(JSON.stringify({
  window_ms: plain,
  window_optim_ms: optimised,
  peak_rss_bytes: peakRss,
  wasm_bytes: wasm.length,
  wasm_bytes_gzip: gzip(wasm),
  weights_bytes: encoder.length + prior.length,
  weights_bytes_gzip: gzip(encoder) + gzip(prior),
  node: process.version,
}));
