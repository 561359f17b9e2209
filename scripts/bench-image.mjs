// The wasm half of `bench image`: loads the image add-on into the package's ImageEncoder in Node
// and times one photo's features, printing one JSON object on stdout.
// Usage: node scripts/bench-image.mjs <runs>
import fs from "node:fs";
import zlib from "node:zlib";
import { ImageEncoder } from "../pkg/node.js";

const runs = Number(process.argv[2]);
const addOn = fs.readFileSync(new URL("../weights/image-efficientnet-lite0.bin", import.meta.url));
const photo = new Uint8Array(fs.readFileSync(new URL("../tests/fixtures/chelsea-224.rgb", import.meta.url)));
const loading = performance.now();
const encoder = new ImageEncoder(addOn);
const loadMs = performance.now() - loading;
let peakRss = 0;
const samples = [];
for (let i = 0; i < runs + 2; i++) {
  const started = performance.now();
  encoder.features(photo);
  if (i >= 2) samples.push(performance.now() - started);
  peakRss = Math.max(peakRss, process.memoryUsage().rss);
}
console.log(JSON.stringify({
  load_ms: loadMs,
  frame_ms: samples,
  peak_rss_bytes: peakRss,
  add_on_bytes_gzip: zlib.gzipSync(addOn, { level: 9 }).length,
  node: process.version,
}));
