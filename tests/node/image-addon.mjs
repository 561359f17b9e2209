// The image add-on through the built package's JS API, as a page uses it: ImageEncoder from the
// add-on's bytes gives a photo's feature equal to the independent numpy forward
// (tests/fixtures/image-reference.json, f16 weights) to 1e-3, the same from RGB bytes, RGBA bytes
// and an ImageData-like object; frames of the wrong size or type and cut add-ons throw clear
// errors; the shipped encoder, which reads no images, refuses a frame's feature in captureWindow
// and LiveSession.see. Usage: node tests/node/image-addon.mjs (after scripts/build-wasm).
import fs from "node:fs";
import path from "node:path";
import assert from "node:assert";
import { fileURLToPath } from "node:url";
import { ImageEncoder, MotionCapture } from "../../pkg/node.js";
import { throwsWith } from "./expect.mjs";

const root = path.join(path.dirname(fileURLToPath(import.meta.url)), "..", "..");
const addOn = fs.readFileSync(path.join(root, "weights/image-efficientnet-lite0.bin"));
const reference = JSON.parse(fs.readFileSync(path.join(root, "tests/fixtures/image-reference.json"), "utf8"));
const rgb = new Uint8Array(fs.readFileSync(path.join(root, "tests/fixtures/chelsea-224.rgb")));

const largestDifference = (a, b) => a.reduce((most, value, i) => Math.max(most, Math.abs(value - b[i])), 0);

const encoder = new ImageEncoder(addOn);
assert.equal(encoder.frameSize, 224);
assert.equal(encoder.featureWidth, 5120);

const expected = reference.cases.find((c) => c.image === "chelsea").features_f16_weights;
const fromRgb = encoder.features(rgb);
const rgba = new Uint8ClampedArray(224 * 224 * 4);
for (let p = 0; p < 224 * 224; p++) rgba.set([rgb[3 * p], rgb[3 * p + 1], rgb[3 * p + 2], 255], 4 * p);
const fromRgba = encoder.features(rgba);
const fromImageData = encoder.features({ data: rgba, width: 224, height: 224 });
const error = largestDifference(fromRgb, expected);
assert.ok(error < 1e-3, `wasm features differ from the reference by ${error}`);
assert.ok(largestDifference(fromRgba, fromRgb) < 1e-6 && largestDifference(fromImageData, fromRgb) < 1e-6, "RGB, RGBA and ImageData give one feature");

throwsWith(() => encoder.features({ data: new Uint8ClampedArray(320 * 240 * 4), width: 320, height: 240 }), "reads exactly 224x224");
throwsWith(() => encoder.features(new Uint8Array(100)), "bytes for a 224x224 frame");
throwsWith(() => encoder.features({ data: rgba, width: 224.5, height: 224 }), "width must be a whole number");
throwsWith(() => encoder.features(new Uint8Array(40_000_000)), "more than");
throwsWith(() => encoder.features("a photo"), "must be an ImageData");
throwsWith(() => encoder.features({ data: [1, 2, 3], width: 1, height: 1 }), "must be an ImageData");
throwsWith(() => new ImageEncoder(addOn.subarray(0, addOn.length - 1000)), "image add-on");
throwsWith(() => new ImageEncoder(fs.readFileSync(path.join(root, "weights/text-static.bin"))), "image add-on");
throwsWith(() => new ImageEncoder("image-efficientnet-lite0.bin"), "must be a Uint8Array");

// The shipped encoder reads no images: its frames are refused, not ignored.
const capture = new MotionCapture(fs.readFileSync(path.join(root, "weights/encoder-cpu.bin")), fs.readFileSync(path.join(root, "weights/vqvae-part_aware-cpu.bin")));
if (capture.imageWidth === undefined) {
  const still = [new Float32Array(64 * 3), new Float32Array(64 * 4).map((_, i) => (i % 4 === 3 ? 1 : 0))];
  throwsWith(() => capture.captureWindow("RP", ...still, 0, null, fromRgb), "reads no images");
  throwsWith(() => capture.startSession({ slots: "RP" }).see(fromRgb), "reads no images");
} else {
  assert.equal(capture.imageWidth, encoder.featureWidth);
}

console.log(JSON.stringify({ largest_difference: error }));
