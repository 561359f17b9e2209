// The capture both wasm timing scripts measure (bench-wasm.mjs, profile-capture.mjs): the packed
// module's MotionCapture, with its embedded weights, on the fixture window's sensors.
import fs from "node:fs";
import { MotionCapture } from "../pkg/node.js";

// A function that captures the fixture window once, with `budget` L-BFGS iterations (0: none).
export function fixtureCapture() {
  const fixture = JSON.parse(fs.readFileSync(new URL("../tests/fixtures/capture-reference.json", import.meta.url), "utf8"));
  const acceleration = Float32Array.from(fixture.acceleration);
  const orientation = Float32Array.from(fixture.orientation);
  const capture = new MotionCapture();
  return (budget) => capture.captureWindow(fixture.slots, acceleration, orientation, budget);
}
