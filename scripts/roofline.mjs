// The wasm half of `bench roofline`: times tools/roofline's wasm32 build (plain exports, no
// wasm-bindgen) on the shapes and probes the native side gives, and prints one JSON object.
// Usage: node --experimental-wasm-relaxed-simd scripts/roofline.mjs '<spec json>'
import fs from "node:fs";

const spec = JSON.parse(process.argv[2]);
const { instance } = await WebAssembly.instantiate(fs.readFileSync(spec.wasm), {});
const { roofline_gemm, roofline_gemm_error, roofline_peak, roofline_probe_flops } = instance.exports;

// Median ms per call of `samples` timings, each of `reps` calls, after one more.
function medianPerCall(reps, work) {
  work(reps);
  const times = [];
  for (let i = 0; i < spec.samples; i++) {
    const started = performance.now();
    work(reps);
    times.push(performance.now() - started);
  }
  times.sort((a, b) => a - b);
  return times[Math.floor((times.length - 1) / 2)] / reps;
}

// V8 first runs wasm as baseline (Liftoff) code and optimises hot functions later: run every
// shape a while before timing any, so each is timed in optimised code.
for (let round = 0; round < 20; round++) {
  for (const [m, k, n, reps] of spec.shapes) roofline_gemm(m, k, n, reps);
}
const gemm_ms = spec.shapes.map(([m, k, n, reps]) => medianPerCall(reps, (r) => roofline_gemm(m, k, n, r)));
const gemm_error = spec.shapes.map(([m, k, n]) => roofline_gemm_error(m, k, n));
const peak_gflops = Array.from({ length: spec.probes }, (_, probe) => {
  if (Number.isNaN(roofline_peak(probe, 1))) return null;
  const ms = medianPerCall(spec.probe_iterations, (iterations) => roofline_peak(probe, iterations));
  return roofline_probe_flops(probe) / (ms * 1e6);
});
console.log(JSON.stringify({ node: process.version, gemm_ms, gemm_error, peak_gflops }));
