#!/usr/bin/env node
// Fuzzes the package's JS API (pkg/node.js) with random arguments of every type: each call must
// return finite numbers or throw an Error with a message; a WebAssembly trap (RuntimeError), a
// call over 10 s or a NaN in an output is a finding. After the run, a known-good capture must
// still work (a trap would have poisoned the instance).
//
//   node tests/node/fuzz-api.mjs [--cases 300] [--seed 23] [--out runs/fuzz-api.json]
//
// Exit status 1 on any finding. Node 20, no dependencies.

import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { parseArgs } from "node:util";
import { ImageEncoder, MotionCapture, MotionDecoder, OrientationFilter, TextEmbedder } from "../../pkg/node.js";

const { values: args } = parseArgs({ options: { cases: { type: "string", default: "300" }, seed: { type: "string", default: "23" }, out: { type: "string" } } });
const root = path.join(path.dirname(fileURLToPath(import.meta.url)), "..", "..");
const HANG_MS = 10_000;

// A small deterministic generator (mulberry32), so a finding's case number remakes it.
let state = Number(args.seed) >>> 0;
const random = () => {
  state = (state + 0x6d2b79f5) >>> 0;
  let t = state;
  t = Math.imul(t ^ (t >>> 15), t | 1);
  t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
  return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
};
const pick = (items) => items[Math.floor(random() * items.length)];

const NUMBERS = [0, -0, 1, -1, 0.5, 3, 4, 9, 16, 64, 100, 1000, 2 ** 31, 2 ** 32, 2 ** 53, 1e15, 1e300, -1e300, 1e-320, NaN, Infinity, -Infinity];
const number = () => (random() < 0.6 ? pick(NUMBERS) : (random() - 0.5) * 10 ** Math.floor(random() * 8));
const LENGTHS = [0, 1, 2, 3, 4, 9, 16 * 6, 64 * 3, 64 * 4, 64 * 6, 64 * 8, 128 * 3];
function array() {
  const length = random() < 0.9 ? pick(LENGTHS) : Math.floor(random() * 5000);
  const fill = random() < 0.7 ? () => (random() - 0.5) * 20 : number;
  const values = Array.from({ length }, fill);
  return random() < 0.5 ? new Float32Array(values) : values;
}
const STRINGS = ["", "LW", "RW", "LP", "RP", "H", "LW+RP", "LP+LW+H", "LW+LW", "XX", "lw", "LW+RP+H+LP", "💥", "a".repeat(10000)];
const OBJECTS = [{}, { length: -1 }, { length: 1e9 }, [], [[1, 2, 3]], ["1", "2", "3"]];
function anything() {
  switch (Math.floor(random() * 7)) {
    case 0: return number();
    case 1: return array();
    case 2: return pick(STRINGS);
    case 3: return pick(OBJECTS);
    case 4: return pick([null, undefined, true, false]);
    case 5: return new Uint32Array(array());
    default: return random() < 0.5 ? number() : array();
  }
}
const maybe = (good) => (random() < 0.7 ? good() : anything());
function options() {
  const o = { slots: maybe(() => pick(STRINGS.slice(1, 8))) };
  if (random() < 0.3) o.hopFrames = maybe(() => pick([1, 8, 16, 48, 64, 65]));
  if (random() < 0.3) o.lagFrames = maybe(() => pick([0, 16, 48]));
  if (random() < 0.3) o.maxGapMs = maybe(() => pick([50, 250, 10_000, 1e300]));
  if (random() < 0.3) o.optimise = maybe(() => ({ iterations: pick([0, 5, 20, 1e9]), timeBudgetMs: pick([1, 50, -1]) }));
  if (random() < 0.2) o.format = maybe(() => ({ accelerationUnit: pick(["g", "m/s2", "G"]), includesGravity: pick([true, false]) }));
  if (random() < 0.2) o.mounting = maybe(() => ({ [pick(["RP", "LW", "XX", ""])]: pick(["watch", "top-down-screen-in", "sideways", { axes: { down: pick(["+x", "-y", "+w"]), out: pick(["+x", "+z"]) } }, 3, null]) }));
  if (random() < 0.1) o[pick(["hop", "slot", "x"])] = 1;
  return o;
}

const weights = { encoder: fs.readFileSync(path.join(root, "weights/encoder-cpu.bin")), prior: fs.readFileSync(path.join(root, "weights/vqvae-part_aware-cpu.bin")) };
const capture = new MotionCapture(weights.encoder, weights.prior);
const decoder = new MotionDecoder(weights.prior);
const embedder = new TextEmbedder();
const addOn = fs.readFileSync(path.join(root, "weights/image-efficientnet-lite0.bin"));
const imageEncoder = new ImageEncoder(addOn);
// Frames: mostly 224 x 224 RGBA or RGB, as bytes or an ImageData-like object, some of other sizes.
function frame() {
  const side = () => (random() < 0.7 ? 224 : pick([0, 1, 223, 225, 512, -1, NaN, 1e9, 2.5]));
  const [width, height] = [side(), side()];
  const channels = random() < 0.8 ? 4 : 3;
  const length = Number.isFinite(width * height) && width * height > 0 && width * height < 600 * 600 ? width * height * channels : pick([0, 7, 224 * 224 * 4 + 1]);
  const bytes = random() < 0.5 ? new Uint8ClampedArray(length) : new Uint8Array(length);
  for (let i = 0; i < bytes.length; i += 97) bytes[i] = Math.floor(random() * 256);
  switch (Math.floor(random() * 4)) {
    case 0: return bytes;
    case 1: return { data: bytes, width, height };
    case 2: return { data: maybe(() => bytes), width: maybe(() => width), height: maybe(() => height) };
    default: return anything();
  }
}
const TEXTS = ["a person walks forward", "A person waves the left hand.", "sits on a chair", "Ça va? Éléphant!", "\u0000\u0001", "  ", "##", "[CLS] [SEP]", "💥🦵", "walk ".repeat(900)];
const text = () => (random() < 0.5 ? pick(TEXTS) : Array.from({ length: Math.floor(random() * 60) }, () => String.fromCharCode(Math.floor(random() * 0x3000))).join(""));
function mutated(bytes) {
  const copy = Uint8Array.from(bytes.subarray(0, random() < 0.2 ? Math.floor(random() * bytes.length) : bytes.length));
  for (let i = 0; i < 1 + Math.floor(random() * 8); i++) if (copy.length) copy[Math.floor(random() * Math.min(copy.length, random() < 0.5 ? 4096 : copy.length))] ^= 1 << Math.floor(random() * 8);
  return copy;
}

// Each operation returns the typed arrays it produced, to check them for NaN.
const OPERATIONS = {
  decode: () => [decoder.decode(maybe(() => new Uint32Array(96).map(() => Math.floor(random() * (random() < 0.9 ? 512 : 600)))), maybe(() => pick([16, 16, 16, 1, 0, 17])))],
  captureWindow: () => {
    // Mostly well-formed windows (LW+RP: 64 frames x 2 slots), with values that may be extreme.
    const values = (n) => {
      const kind = random();
      if (kind < 0.6) return Float32Array.from({ length: n }, () => (random() - 0.5) * 4);
      if (kind < 0.9) return Float32Array.from({ length: n }, () => (random() < 0.99 ? (random() - 0.5) * 4 : number()));
      return array();
    };
    const quaternions = () => {
      const q = values(64 * 2 * 4);
      for (let i = 0; i + 3 < q.length; i += 4) {
        const norm = Math.hypot(q[i], q[i + 1], q[i + 2], q[i + 3]) || 1;
        for (let k = 0; k < 4; k++) q[i + k] /= norm;
      }
      return q;
    };
    // A description feature (384 numbers) is optional, and refused by an encoder without text.
    const description = random() < 0.5 ? undefined : maybe(() => values(384));
    // Likewise a frame's image feature (5120), refused by an encoder that reads no images.
    const image = random() < 0.7 ? undefined : maybe(() => values(5120));
    const window = capture.captureWindow(maybe(() => "LW+RP"), maybe(() => values(64 * 2 * 3)), maybe(quaternions), maybe(() => pick([0, 0, 1, 5])), description, image);
    const out = [window.joints, window.codes];
    window.free();
    return out;
  },
  session: () => {
    const session = capture.startSession(options());
    const out = [];
    let t = number();
    try {
      for (let i = 0; i < 200; i++) {
        t = random() < 0.95 ? t + 10 : number();
        try {
          session.push(maybe(() => pick(["LW", "RP", "LP", "H", "RW"])), t, maybe(() => [0, 9.8, 0]), maybe(() => [0, 0, 0, 1]));
        } catch (error) {
          if (error instanceof WebAssembly.RuntimeError) throw error;
        }
        if (random() < 0.05) {
          const frames = session.step();
          out.push(frames.joints, frames.root);
          frames.free();
        }
        if (random() < 0.01) session[pick(["calibrateStanding", "calibrateSeated", "calibrateTPose"])](maybe(() => pick([1, 2, 5])), random() < 0.5 ? undefined : number());
        if (random() < 0.01) {
          try {
            session[pick(["describe", "feedBack"])](maybe(() => Float32Array.from({ length: 384 }, () => random() - 0.5)));
          } catch (error) {
            if (error instanceof WebAssembly.RuntimeError) throw error;
          }
          try {
            session.see(maybe(() => Float32Array.from({ length: 5120 }, () => random() - 0.5)));
          } catch (error) {
            if (error instanceof WebAssembly.RuntimeError) throw error;
          }
        }
      }
      const last = session.finish();
      out.push(last.joints, last.root);
      last.free();
      session.status();
    } finally {
      session.free();
    }
    return out;
  },
  orientationFilter: () => {
    const filter = new OrientationFilter();
    const out = [];
    for (let i = 0; i < 20; i++) {
      try {
        out.push(filter.update(maybe(() => i * 10), maybe(() => [0, 0, 9.81]), maybe(() => [0.1, 0, 0])));
      } catch (error) {
        if (error instanceof WebAssembly.RuntimeError) throw error;
      }
    }
    filter.free();
    return out;
  },
  embedText: () => {
    const feature = embedder.embed(maybe(text));
    return [feature];
  },
  imageFeatures: () => [imageEncoder.features(frame())],
  loadImageEncoder: () => {
    new ImageEncoder(random() < 0.8 ? mutated(addOn) : anything()).free();
    return [];
  },
  loadTextTable: () => {
    new TextEmbedder(random() < 0.8 ? mutated(fs.readFileSync(path.join(root, "weights/text-static.bin"))) : anything()).free();
    return [];
  },
  loadDecoder: () => {
    new MotionDecoder(random() < 0.8 ? mutated(weights.prior) : anything()).free();
    return [];
  },
  loadCapture: () => {
    new MotionCapture(random() < 0.8 ? mutated(weights.encoder) : anything(), weights.prior).free();
    return [];
  },
  // The feedback loop's encoder: a mutated one that loads is then read by the sessions' feedBack.
  loadFeedbackEncoder: () => {
    capture.loadFeedbackEncoder(random() < 0.8 ? mutated(weights.encoder) : anything(), random() < 0.9 ? weights.prior : anything());
    return [];
  },
};

const names = Object.keys(OPERATIONS);
const figures = Object.fromEntries(names.map((name) => [name, { cases: 0, returned: 0, refused: 0, traps: 0, hangs: 0, nan_outputs: 0, slowest_ms: 0 }]));
const findings = [];
const cases = Number(args.cases);
for (let c = 0; c < cases; c++) {
  const name = names[c % names.length];
  const row = figures[name];
  row.cases++;
  const started = performance.now();
  try {
    const outputs = OPERATIONS[name]();
    row.returned++;
    if (outputs.some((o) => o && Array.from(o).some((v) => Number.isNaN(v)))) {
      row.nan_outputs++;
      findings.push({ case: c, operation: name, finding: "NaN output" });
    }
  } catch (error) {
    if (error instanceof WebAssembly.RuntimeError) {
      row.traps++;
      findings.push({ case: c, operation: name, finding: `trap: ${error.message}` });
    } else if (error instanceof Error && error.message) {
      row.refused++;
    } else {
      findings.push({ case: c, operation: name, finding: `threw a non-Error: ${String(error)}` });
    }
  }
  const ms = performance.now() - started;
  row.slowest_ms = Math.max(row.slowest_ms, ms);
  if (ms > HANG_MS) {
    row.hangs++;
    findings.push({ case: c, operation: name, finding: `took ${ms.toFixed(0)} ms` });
  }
}

// The instance still works after every refusal.
let stillWorks = false;
try {
  const still = capture.captureWindow("RP", new Float32Array(64 * 3), new Float32Array(64 * 4).map((_, i) => (i % 4 === 3 ? 1 : 0)), 0);
  stillWorks = still.joints.length === 64 * 22 * 3 && Array.from(still.joints).every(Number.isFinite);
} catch (error) {
  findings.push({ finding: `after the run: ${error.message}` });
}
if (!stillWorks) findings.push({ finding: "a known-good capture failed after the run" });
const summary = { cases, seed: Number(args.seed), operations: figures, findings, still_works: stillWorks };
console.log(JSON.stringify(summary, null, 1));
if (args.out) fs.writeFileSync(args.out, JSON.stringify(summary, null, 1) + "\n");
process.exit(findings.length === 0 ? 0 : 1);
