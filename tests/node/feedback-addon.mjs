// The feedback loop's add-on through the built package's JS API, as the PWA uses it: the encoder
// fine-tuned on generated descriptions (weights/encoder-cpu-generated-tuned.f16.bin, served beside
// the page) loaded into the embedded capture reads what LiveSession.feedBack gives, in sessions
// started before or after it was loaded, while a typed description (describe) and the IMUs alone
// stay the embedded encoder's; without the add-on feedBack reads as describe does; wrong bytes,
// another VQ-VAE and a cut file throw clear errors. Usage: node tests/node/feedback-addon.mjs
// (after scripts/build-wasm).
import fs from "node:fs";
import path from "node:path";
import assert from "node:assert";
import { fileURLToPath } from "node:url";
import { MotionCapture } from "../../pkg/node.js";
import { throwsWith } from "./expect.mjs";

const root = path.join(path.dirname(fileURLToPath(import.meta.url)), "..", "..");
const addOn = fs.readFileSync(path.join(root, "weights/encoder-cpu-generated-tuned.f16.bin"));
// A real description's MiniLM feature (the capture fixture's: "A person waves someone over in an
// ordinary way, bowing the upper body."), so both encoders read what they were trained on.
const reference = JSON.parse(fs.readFileSync(path.join(root, "tests/fixtures/capture-reference.json"), "utf8"));
const feature = Float32Array.from(reference.described.feature);

/** 6 s of a moving phone in the right pocket and a watch on the left wrist, 50 Hz. */
function play(session) {
  const frames = [];
  for (let i = 0; i < 300; i++) {
    const t = i / 50;
    for (const [slot, phase] of [["RP", 0], ["LW", 1]]) {
      const acceleration = [Math.sin(3 * t + phase), 0.5 * Math.cos(2 * t), Math.sin(t + phase)];
      const orientation = [40 * Math.sin(t + phase), 20 * Math.sin(1.3 * t), 10 * Math.cos(0.7 * t)];
      session.push(slot, i * 20, acceleration, orientation);
    }
    if (i % 25 === 24) frames.push(...session.step().joints);
  }
  frames.push(...session.finish().joints);
  session.free();
  return Float32Array.from(frames);
}

const largestDifference = (a, b) => {
  assert.equal(a.length, b.length, "the same frames");
  return a.reduce((most, value, i) => Math.max(most, Math.abs(value - b[i])), 0);
};

const plain = new MotionCapture();
const run = (capture, read) => {
  const session = capture.startSession({ slots: "RP+LW" });
  read?.(session);
  return play(session);
};
const typed = run(plain, (s) => s.describe(feature));
const alone = run(plain);
assert.ok(largestDifference(run(plain, (s) => s.feedBack(feature)), typed) < 1e-6, "without the add-on a fed-back description reads as a typed one");

const looped = new MotionCapture();
assert.equal(looped.hasFeedbackEncoder, false);
throwsWith(() => looped.loadFeedbackEncoder("encoder-cpu-generated-tuned.f16.bin"), "must be a Uint8Array");
throwsWith(() => looped.loadFeedbackEncoder(addOn.subarray(0, addOn.length - 1000)), "damaged");
throwsWith(() => looped.loadFeedbackEncoder(fs.readFileSync(path.join(root, "weights/text-static.bin"))), "not EGO4OEN1 weights");
throwsWith(() => looped.loadFeedbackEncoder(addOn, fs.readFileSync(path.join(root, "weights/vqvae-part_aware-cpu.bin"))), "this capture's VQ-VAE");
assert.equal(looped.hasFeedbackEncoder, false, "a refused add-on leaves none");
// A session started before the add-on is loaded reads fed-back descriptions with it afterwards.
const early = looped.startSession({ slots: "RP+LW" });
looped.loadFeedbackEncoder(addOn);
assert.equal(looped.hasFeedbackEncoder, true);
early.feedBack(feature);
const fedBack = play(early);
const moved = largestDifference(fedBack, typed);
assert.ok(moved > 1e-3, `the add-on read the fed-back description like the embedded encoder (moved ${moved} m)`);
assert.ok(largestDifference(run(looped, (s) => s.feedBack(feature)), fedBack) < 1e-6, "every session reads fed-back descriptions with the add-on");
assert.ok(largestDifference(run(looped, (s) => s.describe(feature)), typed) < 1e-6, "a typed description stays the embedded encoder's");
assert.ok(largestDifference(run(looped), alone) < 1e-6, "the IMUs alone stay the embedded encoder's");
throwsWith(() => run(looped, (s) => s.feedBack(new Float32Array(10))), "384");

console.log(JSON.stringify({ add_on_bytes: addOn.length, fed_back_moved_m: +moved.toFixed(4) }));
