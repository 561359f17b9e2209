// The phone's own motion sensors in the browser: the permission flow (iOS asks from a tap), the
// Generic Sensor API where it works (AbsoluteOrientationSensor quaternion + LinearAcceleration or
// Accelerometer), else devicemotion (accelerationIncludingGravity) + deviceorientation (degrees).
// Chromium caps Generic Sensor frequencies at 60 Hz. Timestamps are epoch milliseconds:
// performance.timeOrigin + the event's (or reading's) time.

export class PermissionError extends Error {}

export const epochMs = (highResTime) => performance.timeOrigin + highResTime;

/**
 * Asks for motion and orientation access where the browser wants it asked (iOS 13+). Call it
 * first thing in a tap handler: the request must start inside the user gesture. Resolves when
 * granted or not needed; rejects with a PermissionError saying what to do otherwise.
 */
export function requestMotionPermission() {
  const asks = [];
  for (const type of [globalThis.DeviceMotionEvent, globalThis.DeviceOrientationEvent]) {
    if (type && typeof type.requestPermission === "function") asks.push(type.requestPermission());
  }
  if (asks.length === 0) return Promise.resolve("not needed");
  return Promise.all(asks).then(
    (answers) => {
      if (answers.every((a) => a === "granted")) return "granted";
      throw new PermissionError(
        "Motion & orientation access was denied, so the phone's sensors cannot be read.\n" +
        "On iPhone: close this tab, open it again and tap Start, then choose Allow. If Safari no longer asks, " +
        "allow it in Settings › Apps › Safari › Motion & Orientation Access (or the website settings, aA in the address bar).");
    },
    (error) => {
      if (error && error.name === "NotAllowedError") {
        throw new PermissionError(
          "The browser refused to ask for motion & orientation access (NotAllowedError): it must be asked from a tap. " +
          "Tap Start again; if it keeps failing, reload the page.");
      }
      throw new PermissionError(`Could not ask for motion & orientation access: ${error?.message ?? error}`);
    });
}

/** Generic Sensor API: resolves to a started source or null when it is missing or gives nothing. */
async function genericSensors(frequency, onSample, waitMs) {
  const { AbsoluteOrientationSensor, LinearAccelerationSensor, Accelerometer } = globalThis;
  if (typeof AbsoluteOrientationSensor !== "function" || (typeof LinearAccelerationSensor !== "function" && typeof Accelerometer !== "function")) return null;
  if (navigator.permissions?.query) {
    try {
      const names = ["accelerometer", "gyroscope", "magnetometer"];
      const states = await Promise.all(names.map((name) => navigator.permissions.query({ name }).then((p) => p.state, () => "prompt")));
      if (states.includes("denied")) return null;
    } catch { /* some browsers do not know these names: try the sensors */ }
  }
  let orientation, acceleration;
  const linear = typeof LinearAccelerationSensor === "function";
  try {
    orientation = new AbsoluteOrientationSensor({ frequency, referenceFrame: "device" });
    acceleration = linear ? new LinearAccelerationSensor({ frequency, referenceFrame: "device" }) : new Accelerometer({ frequency, referenceFrame: "device" });
  } catch {
    return null; // SecurityError (permissions policy) or a missing sensor
  }
  const format = { accelerationUnit: "m/s2", accelerationFrame: "device", includesGravity: !linear, orientation: "quaternion-xyzw" };
  let quaternion = null;
  let started = false;
  const ok = await new Promise((resolve) => {
    const timer = setTimeout(() => resolve(false), waitMs);
    const fail = () => { clearTimeout(timer); resolve(false); };
    orientation.addEventListener("error", fail, { once: true });
    acceleration.addEventListener("error", fail, { once: true });
    orientation.addEventListener("reading", () => { quaternion = orientation.quaternion; });
    acceleration.addEventListener("reading", () => {
      if (!quaternion) return;
      if (!started) { started = true; clearTimeout(timer); resolve(true); }
      onSample(epochMs(acceleration.timestamp), [acceleration.x, acceleration.y, acceleration.z], Array.from(quaternion), performance.now());
    });
    try {
      orientation.start();
      acceleration.start();
    } catch { fail(); }
  });
  if (!ok) {
    orientation.stop();
    acceleration.stop();
    return null;
  }
  return { kind: "Generic Sensor API", format, stop() { orientation.stop(); acceleration.stop(); } };
}

/** devicemotion + deviceorientation: always available to listen to (events may never come). */
function deviceEvents(onSample) {
  let euler = null;
  const orientationEvent = "ondeviceorientationabsolute" in window ? "deviceorientationabsolute" : "deviceorientation";
  let absoluteSeen = false;
  const onOrientation = (event) => {
    if (event.alpha === null || event.beta === null || event.gamma === null) return;
    if (event.type === "deviceorientationabsolute") absoluteSeen = true;
    else if (absoluteSeen) return;
    euler = [event.alpha, event.beta, event.gamma];
  };
  const onMotion = (event) => {
    const a = event.accelerationIncludingGravity;
    if (!euler || !a || a.x === null || a.y === null || a.z === null) return;
    onSample(epochMs(event.timeStamp), [a.x, a.y, a.z], euler, event.timeStamp);
  };
  window.addEventListener("deviceorientation", onOrientation);
  if (orientationEvent !== "deviceorientation") window.addEventListener(orientationEvent, onOrientation);
  window.addEventListener("devicemotion", onMotion);
  return {
    kind: "devicemotion + deviceorientation",
    format: { accelerationUnit: "m/s2", accelerationFrame: "device", includesGravity: true, orientation: "euler-degrees" },
    stop() {
      window.removeEventListener("deviceorientation", onOrientation);
      window.removeEventListener(orientationEvent, onOrientation);
      window.removeEventListener("devicemotion", onMotion);
    },
  };
}

/**
 * Starts the best phone source. `onSample(timeMs, acceleration, orientation, arrivedAt)` receives
 * samples in the returned `format` (the session's format for the phone's slot) once `attach`
 * is called; samples before that are dropped.
 */
export async function startPhoneSensors({ frequency = 60, prefer = "auto", waitMs = 1500 } = {}) {
  let sink = null;
  const forward = (...args) => sink?.(...args);
  const source = (prefer !== "devicemotion" && await genericSensors(frequency, forward, waitMs)) || deviceEvents(forward);
  return { ...source, attach(callback) { sink = callback; } };
}
