// Replays real phone + watch recordings (sp-sw-har: a phone in a trouser pocket and a smartwatch,
// accelerometer with gravity and gyroscope at about 100 Hz, UNIX ms timestamps) through the wasm
// package's session API with their real timestamps: orientation from OrientationFilter, a seated
// calibration over the opening SEATED segment (every execution starts seated), then the whole sequence.
// Checks that each yields a full-body motion covering the recording with no errors, that a
// calibration carried to a second session captures the same, and that bad
// input throws the documented errors. Usage: node tests/node/replay-sp-sw-har.mjs (after
// scripts/build-wasm and scripts/unpack-data). The phone is taken to be in the right pocket and
// the watch on the left wrist (the data does not say which).
import fs from "node:fs";
import path from "node:path";
import assert from "node:assert";
import { fileURLToPath } from "node:url";
import { MotionCapture, OrientationFilter } from "../../pkg/node.js";
import { readSpSwHar, spSwHarFile, spSwHarPhoneMounting } from "../../scripts/sp-sw-har.mjs";
import { throwsWith } from "./expect.mjs";

const root = path.join(path.dirname(fileURLToPath(import.meta.url)), "..", "..");
const data = path.join(root, "data/sp-sw-har/DATA");
const executions = ["s01_01", "s05_03", "s10_02", "s16_04", "s23_01"];

// The weight files passed in, as a page hosting its own would (the pack test uses the embedded ones).
const capture = new MotionCapture(
  fs.readFileSync(path.join(root, "weights/encoder-cpu.bin")),
  fs.readFileSync(path.join(root, "weights/vqvae-part_aware-cpu.bin")));
const options = { slots: "RP+LW", format: { includesGravity: true, orientation: "quaternion-xyzw" } };

const summary = [];
for (const execution of executions) {
  const devices = { RP: readSpSwHar(spSwHarFile(data, execution, "sp")), LW: readSpSwHar(spSwHarFile(data, execution, "sw")) };
  const events = Object.entries(devices)
    .flatMap(([slot, rows]) => rows.map((row) => ({ slot, ...row })))
    .sort((a, b) => a.t - b.t);
  const start = Math.max(devices.RP[0].t, devices.LW[0].t);
  const end = Math.min(devices.RP.at(-1).t, devices.LW.at(-1).t);
  const filters = { RP: new OrientationFilter(), LW: new OrientationFilter() };
  // The phone sat in the pocket as executions_info.csv says, which gives its heading.
  const sessionOptions = { ...options, mounting: { RP: spSwHarPhoneMounting(data, execution) } };
  const session = capture.startSession(sessionOptions);
  // The first execution also through a session fed the same, calibrated by carrying the first's.
  const carried = execution === executions[0] ? capture.startSession(sessionOptions) : null;
  const carriedFrames = [];
  const frames = [];
  const labels = [];
  let calibrated = false;
  let calibratedAt = start;
  let pushed = 0;
  for (const event of events) {
    const quaternion = filters[event.slot].update(event.t, event.acc, event.gyro);
    if (event.t < start || event.t > end) continue;
    if (!calibrated && event.label !== "SEATED") {
      // The end of the opening seated segment: calibrate over its last second (or all of it).
      const seated = (event.t - start) / 1000;
      assert.ok(seated >= 0.3, `${execution} starts seated (${seated} s)`);
      session.calibrateSeated(Math.min(1.0, seated - 0.05));
      assert.strictEqual(session.calibration().pose, "seated");
      carried?.restoreCalibration(session.calibration());
      calibrated = true;
      calibratedAt = event.t;
    }
    session.push(event.slot, event.t, event.acc, quaternion);
    carried?.push(event.slot, event.t, event.acc, quaternion);
    labels.push([event.t, event.label]);
    if (++pushed % 50 === 0) {
      frames.push(session.step());
      if (carried) carriedFrames.push(carried.step());
    }
  }
  frames.push(session.finish());
  const joints = frames.flatMap((out) => Array.from(out.joints));
  if (carried) {
    carriedFrames.push(carried.finish());
    assert.deepStrictEqual(carriedFrames.flatMap((out) => Array.from(out.joints)), joints, `${execution}: a carried calibration captures what the calibration in place does`);
  }
  const count = joints.length / 66;
  const seconds = (end - calibratedAt) / 1000;
  assert.ok(joints.every(Number.isFinite), `${execution}: every joint is finite`);
  assert.ok(count >= 0.9 * seconds * 20, `${execution}: ${count} frames for ${seconds.toFixed(1)} s`);
  // Frames arrive in order with none missing.
  let next = 0;
  for (const out of frames) {
    if (out.frames === 0) continue;
    assert.strictEqual(out.firstFrame, next, `${execution}: frames in order`);
    next += out.frames;
  }
  // Pelvis height above the lowest foot, per label: seated lower than walking.
  const status = session.status();
  const labelAt = (frame) => {
    const t = labels[0][0] + frame * 50;
    let label = labels[0][1];
    for (const [time, name] of labels) { if (time > t) break; label = name; }
    return label;
  };
  const heights = {};
  for (let f = 0; f < count; f++) {
    const y = (j) => joints[f * 66 + j * 3 + 1];
    const label = labelAt(f);
    (heights[label] ??= []).push(y(0) - Math.min(y(10), y(11)));
  }
  const meanHeight = Object.fromEntries(Object.entries(heights).map(([k, v]) => [k, +(v.reduce((a, b) => a + b, 0) / v.length).toFixed(3)]));
  summary.push({ execution, seconds: +seconds.toFixed(1), frames: count, windows: status.windows, gaps: status.gaps, rateHz: status.rateHz.map((r) => +r.toFixed(1)), pelvisHeightByLabel: meanHeight });
}

// Bad input: each throws the documented error, and the session keeps working after it.
const session = capture.startSession(options);
assert.strictEqual(session.calibration(), undefined, "no calibration to carry before one");
const standing = capture.startSession({ ...options, slots: "RP" });
for (let i = 0; i < 100; i++) standing.push("RP", i * 10, [0, 0, 9.81], [0, 0, 0, 1]);
standing.calibrateStanding(0.5);
throwsWith(() => session.restoreCalibration(standing.calibration()), "a calibration of RP cannot calibrate a session of RP+LW");
session.push("RP", 1000, [0, 9.8, 0], [0, 0, 0, 1]);
throwsWith(() => session.push("RP", 990, [0, 9.8, 0], [0, 0, 0, 1]), "before the previous");
throwsWith(() => session.push("RP", 1010, [NaN, 9.8, 0], [0, 0, 0, 1]), "NaN");
throwsWith(() => session.push("LK", 1010, [0, 9.8, 0], [0, 0, 0, 1]), "unknown sensor slot 'LK'");
throwsWith(() => session.push("H", 1010, [0, 9.8, 0], [0, 0, 0, 1]), "slot H is not worn");
throwsWith(() => session.push("RP", 1010, [0, 9.8], [0, 0, 0, 1]), "3 values");
throwsWith(() => capture.startSession({ slots: "" }), "unknown sensor slot ''");
throwsWith(() => capture.startSession({ slots: "RP", hopFrame: 8 }), "unknown field");
// Found by fuzzing: NaN and Infinity became defaults on their way through JSON.
throwsWith(() => capture.startSession({ slots: "RP", hopFrames: NaN }), "options.hopFrames is NaN");
throwsWith(() => capture.startSession({ slots: "RP", optimise: { iterations: Infinity } }), "options.optimise.iterations is Infinity");
throwsWith(() => capture.startSession({ slots: "RP", maxGapMs: 1e300 }), "maxGapMs");
throwsWith(() => session.push("RP", 1010 + 1e12, [0, 9.8, 0], [0, 0, 0, 1]), "more than an hour");
// Found by fuzzing: arguments of the wrong type trapped in the glue, NaN iterations became 0.
throwsWith(() => session.push({}, 1010, [0, 9.8, 0], [0, 0, 0, 1]), "slot must be a string");
throwsWith(() => session.push("RP", 1010, { length: -1 }, [0, 0, 0, 1]), "acceleration must be a Float32Array or an array of numbers");
throwsWith(() => session.push("RP", 1010, [0, "9.8", 0], [0, 0, 0, 1]), "not a number");
throwsWith(() => capture.captureWindow("RP", new Float32Array(64 * 3), new Float32Array(64 * 4), NaN), "iterations must be a whole number");
throwsWith(() => capture.captureWindow("RP", new Float32Array(64 * 3), new Float32Array(64 * 4), 1e9), "iterations must be a whole number");
throwsWith(() => capture.startSession({ slots: "RP", optimise: { iterations: 1e9 } }), "more than 1000");
// A description's feature: 384 finite numbers, read only by an encoder that reads text.
const still = [new Float32Array(64 * 3), new Float32Array(64 * 4).map((_, i) => (i % 4 === 3 ? 1 : 0))];
const unit = new Float32Array(384).fill(1 / Math.sqrt(384));
if (capture.textWidth === undefined) {
  throwsWith(() => capture.captureWindow("RP", ...still, 0, unit), "reads no text");
  throwsWith(() => session.describe(unit), "reads no text");
} else {
  assert.strictEqual(capture.textWidth, 384);
  const described = capture.captureWindow("RP", ...still, 0, unit);
  assert.ok(Array.from(described.joints).every(Number.isFinite));
  described.free();
  throwsWith(() => capture.captureWindow("RP", ...still, 0, new Float32Array(383)), "384");
  throwsWith(() => session.describe(new Float32Array(384).fill(NaN)), "not finite");
  session.describe(unit);
  session.describe(null);
}
throwsWith(() => capture.captureWindow("RP", ...still, 0, "waving"), "description must be a Float32Array");
const filter = new OrientationFilter();
throwsWith(() => filter.update(0, { length: -1 }, [0, 0, 0]), "acceleration must be");
filter.update(0, [0, 0, 9.81], [0, 0, 0]);
throwsWith(() => filter.update(10, [0, 0, 9.81], [1e38, 0, 0]), "rad/s");
const after = filter.update(20, [0, 0, 9.81], [0, 0, 0]);
assert.ok(Array.from(after).every(Number.isFinite), "the filter keeps working after a refused sample");
session.push("RP", 1010, [0, 9.8, 0], [0, 0, 0, 1]);
assert.deepStrictEqual(session.status().samples, [2, 0]);

console.log(JSON.stringify({ replayed: summary }, null, 1));
