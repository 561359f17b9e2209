// The page: sets up the devices the user wears, runs one capture session over them (live or a
// replayed recording), plays the frames it gives out at 20 fps on the 3D view, and exposes
// window.ego4o for tests (see the end of the file).
import init, { ImageEncoder, MotionCapture, OrientationFilter, TextEmbedder, jointNames } from "/pkg/ego4o.js";
import { Pipeline, MOTION_FPS, percentiles } from "./capture.js";
import { requestMotionPermission, startPhoneSensors, PermissionError } from "./sources.js";
import { createRelaySession, RelayListener, STREAMS } from "./relay.js";
import { readSensorLoggerFiles, demoStreams, playStreams } from "./recording.js";
import { Describer } from "./describe.js";
import { Doing } from "./doing.js";
import { Camera } from "./camera.js";

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const COUNTDOWN_S = Number(params.get("countdown") ?? 3);
const CALIBRATION_S = 3;
const STEP_EVERY_MS = 100;
const FRAME_MS = 1000 / MOTION_FPS;
/** The feedback loop's encoder, fine-tuned on generated descriptions (not in the package). */
const LOOP_ADD_ON_URL = "addons/encoder-cpu-generated-tuned.f16.bin";
const SLOT_NAMES = { LW: "left wrist", RW: "right wrist", LP: "left pocket", RP: "right pocket", H: "head" };

// What tests read (window.ego4o); also the page's own state.
const hooks = {
  state: "loading",
  wasmReady: false,
  webgl: false,
  source: null,
  pushUrl: null,
  permission: null,
  framesReceived: 0,
  framesRendered: 0,
  lastFrameAt: null,
  lastJoints: null,
  latencies: [],
  stepMs: [],
  errors: [],
  calibrated: false,
  /** The live session's mounting option (how the phone sits in its pocket). */
  mounting: null,
  replay: null,
  relay: null,
  jointNames: [],
  wasm: { OrientationFilter },
};

let capture = null;
let view = null;
let describer = null; // descriptions of the latest window from the server (describe.js)
let doing = null; // what the person says they are doing, or fed-back descriptions (doing.js)
let camera = null; // frames from a head camera or a video for the image token (camera.js)
let run = null; // the current live or replay run: { pipeline, clock(), stop() }

// ---------------------------------------------------------------------------------------------
// Messages

function showMessage(text, kind = "error") {
  const box = $("message");
  box.textContent = text;
  box.dataset.kind = kind;
  box.hidden = false;
  if (kind === "error") hooks.errors.push(text);
}

function clearMessage() {
  $("message").hidden = true;
  $("message").textContent = "";
}

function setMode(text) {
  hooks.state = text;
  $("mode").textContent = text;
}

// ---------------------------------------------------------------------------------------------
// Playback of the frames given out: 20 fps (times the replay speed), right after the previous
// batch, never more than 200 ms behind the batch's arrival (late frames are then skipped).

const playback = { queue: [], lastDue: -Infinity, speed: 1, dirty: true };
// The first draw (the rest pose) happens in the first animation frame.

function onFrames(result) {
  if (!result) return;
  describer?.offer(result.codes);
  hooks.framesReceived += result.frames;
  hooks.stepMs.push(result.stepMs);
  const now = performance.now();
  const interval = FRAME_MS / playback.speed;
  let start = Math.max(now, playback.lastDue + interval);
  if (start - now > 200) {
    for (const f of playback.queue) f.due = now;
    start = now;
  }
  for (let k = 0; k < result.frames; k++) {
    playback.queue.push({
      joints: result.joints,
      offset: k * 66,
      due: start + k * interval,
      batch: k === 0 ? { neededAt: result.neededAt, neededSlot: result.neededSlot, arrivedAt: now, stepMs: result.stepMs, firstFrame: result.firstFrame, frames: result.frames } : null,
    });
  }
  playback.lastDue = start + (result.frames - 1) * interval;
}

function resetPlayback(speed = 1) {
  playback.queue = [];
  playback.lastDue = -Infinity;
  playback.speed = speed;
}

function animate() {
  requestAnimationFrame(animate);
  const now = performance.now();
  let frame = null;
  const batches = [];
  while (playback.queue.length && playback.queue[0].due <= now) {
    frame = playback.queue.shift();
    if (frame.batch) batches.push(frame.batch);
  }
  if (frame) {
    const pose = frame.joints.subarray(frame.offset, frame.offset + 66);
    if (view) view.setPose(pose);
    hooks.lastJoints = pose;
    playback.dirty = true;
  }
  // Software WebGL costs milliseconds a draw: draw only a new pose or a moved orbit.
  if (view) view.render(playback.dirty);
  playback.dirty = false;
  if (frame) {
    const drawnAt = performance.now();
    hooks.framesRendered++;
    hooks.lastFrameAt = drawnAt;
    for (const b of batches) {
      const latencyMs = b.neededAt === null ? null : drawnAt - b.neededAt;
      if (latencyMs !== null) hooks.latencies.push({ latencyMs, neededAt: b.neededAt, neededSlot: b.neededSlot, arrivedAt: b.arrivedAt, drawnAt, stepMs: b.stepMs, firstFrame: b.firstFrame, frames: b.frames });
      performance.mark("ego4o-frame", { detail: { firstFrame: b.firstFrame, latencyMs } });
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Runs: the step timer and the status table, shared by live capture and replay.

function startRun(pipeline, { clock, stop, speed = 1, label }) {
  resetPlayback(speed);
  hooks.calibrated = false;
  // step() on a timer, and at once when the samples that complete the next window are in.
  let soon = null;
  let eager = true;
  const step = () => {
    soon = null;
    if (run?.pipeline !== pipeline) return;
    const wasReady = pipeline.ready();
    try {
      const result = pipeline.step();
      if (result) eager = true;
      else if (wasReady) eager = false; // the estimate is off (a gap): the timer alone until frames come
      onFrames(result);
    } catch (error) {
      showMessage(`Capture stopped: ${error.message}`);
      stopRun();
    }
  };
  const timer = setInterval(step, STEP_EVERY_MS);
  pipeline.onPushed = () => {
    if (eager && soon === null && pipeline.ready()) soon = setTimeout(step, 0);
  };
  const statusTimer = setInterval(renderStatus, 500);
  if (doing?.feature) readDescription(pipeline, doing.feature, doing.source);
  if (camera?.feature) pipeline.see(camera.feature);
  run = {
    pipeline, clock, label,
    stop() {
      clearInterval(timer);
      clearTimeout(soon);
      clearInterval(statusTimer);
      stop?.();
      renderStatus();
      pipeline.close();
    },
  };
  renderStatus();
  return run;
}

/** A description for the windows from now on: typed ones to the package's encoder, fed-back
 * ones to the loop's (see doing.js). */
function readDescription(pipeline, feature, source) {
  if (source === "described") pipeline?.feedBack(feature);
  else pipeline?.describe(feature);
}

/** Fetches the loop's encoder once and hands it to the capture (its sessions read it at once). */
async function loadLoopEncoder() {
  if (capture.hasFeedbackEncoder) return;
  const response = await fetch(LOOP_ADD_ON_URL);
  if (!response.ok) throw new Error(`the loop's encoder is not served here (${response.status} for ${LOOP_ADD_ON_URL})`);
  capture.loadFeedbackEncoder(new Uint8Array(await response.arrayBuffer()), null);
}

function stopRun() {
  if (!run) return;
  const current = run;
  run = null;
  current.stop();
  $("start").hidden = false;
  $("stop").hidden = true;
  $("stop-replay").hidden = true;
  $("calibration").hidden = true;
  setMode("stopped");
}

function sensorStatus() {
  if (!run || run.pipeline.closed) return null;
  const s = run.pipeline.status();
  const now = run.clock();
  return {
    slots: run.pipeline.slots.map((slot, i) => ({
      slot,
      device: run.pipeline.devices[slot] ?? "",
      samples: s.samples[i],
      rateHz: s.rateHz[i],
      lastSampleAgeMs: s.lastSampleMs[i] === null ? null : Math.max(0, now - s.lastSampleMs[i]),
    })),
    windows: s.windows,
    framesResampled: s.framesResampled,
    framesGivenOut: s.framesGivenOut,
    gaps: s.gaps,
    calibrated: s.calibrated,
    pushErrors: s.pushErrors,
    lastPushError: s.lastPushError,
  };
}

function renderStatus() {
  const s = sensorStatus();
  const body = $("sensor-rows");
  if (!s) return;
  body.replaceChildren(...s.slots.map((row) => {
    const tr = document.createElement("tr");
    tr.dataset.slot = row.slot;
    const age = row.lastSampleAgeMs;
    const cells = [
      `${row.slot} (${SLOT_NAMES[row.slot]})`,
      row.device,
      String(row.samples),
      `${row.rateHz.toFixed(0)} Hz`,
      age === null ? "none yet" : age < 1000 ? `${age.toFixed(0)} ms ago` : `${(age / 1000).toFixed(1)} s ago`,
    ];
    for (const [i, text] of cells.entries()) {
      const td = document.createElement("td");
      td.textContent = text;
      if (i === 4) td.className = age === null || age > 1000 ? "stale" : "fresh";
      tr.appendChild(td);
    }
    return tr;
  }));
  $("session-line").textContent =
    `windows ${s.windows} · frames ${s.framesGivenOut} · gaps ${s.gaps} · ${s.calibrated ? "calibrated" : "not calibrated"}` +
    (s.pushErrors ? ` · ${s.pushErrors} samples refused (${s.lastPushError})` : "");
}

// ---------------------------------------------------------------------------------------------
// Live capture

function readPlan() {
  const phone = $("phone-slot").value;
  const phoneSource = $("phone-source").value;
  const watch = $("watch-slot").value;
  const head = $("headphones").checked;
  const slots = [phone, watch, head ? "H" : ""].filter(Boolean);
  if (slots.length === 0) throw new Error("Choose at least one device: the phone, a watch or AirPods.");
  const dup = slots.find((s, i) => slots.indexOf(s) !== i);
  if (dup) throw new Error(`Two devices are on the same place (${SLOT_NAMES[dup]}): with a watch on that wrist, hold the phone in the other hand or keep it in a pocket.`);
  return { phone, phoneSource, watch, head, slots, relay: Boolean(watch || head || (phone && phoneSource === "relay")) };
}

async function onStart() {
  clearMessage();
  let plan;
  try {
    plan = readPlan();
  } catch (error) {
    return showMessage(error.message);
  }
  const browserPhone = plan.phone && plan.phoneSource === "browser";
  if (browserPhone && !window.isSecureContext) {
    return showMessage("The phone's motion sensors are only given to secure pages: open this page over HTTPS (or on localhost).");
  }
  // iOS: the permission request must start inside this tap, before anything is awaited.
  const permission = browserPhone ? requestMotionPermission() : Promise.resolve("not needed");
  $("start").disabled = true;
  try {
    hooks.permission = await permission;
  } catch (error) {
    hooks.permission = "denied";
    $("start").disabled = false;
    return showMessage(error instanceof PermissionError ? error.message : `Motion access failed: ${error.message}`);
  }
  stopRun();
  setMode("starting");
  let source = null;
  let relay = null;
  try {
    const formats = {};
    const devices = {};
    if (browserPhone) {
      source = await startPhoneSensors({ prefer: params.get("source") ?? "auto" });
      hooks.source = source.kind;
      formats[plan.phone] = source.format;
      devices[plan.phone] = `this phone (${source.kind})`;
    } else if (plan.phone) {
      formats[plan.phone] = STREAMS.phone.format;
      devices[plan.phone] = "phone via Sensor Logger";
    }
    if (plan.watch) { formats[plan.watch] = STREAMS.wristmotion.format; devices[plan.watch] = "watch via Sensor Logger"; }
    if (plan.head) { formats.H = STREAMS.headphone.format; devices.H = "AirPods via Sensor Logger"; }
    let relaySession = null;
    if (plan.relay) {
      try {
        relaySession = await createRelaySession();
      } catch (error) {
        throw new Error(`The relay for Sensor Logger is unreachable (${error.message}). Watch and AirPods data need this page's server; without them, choose "none" for the watch.`);
      }
      hooks.pushUrl = relaySession.pushUrl;
      $("push-url").textContent = relaySession.pushUrl;
      $("relay").hidden = false;
    } else {
      $("relay").hidden = true;
    }
    const mounting = phoneMounting(plan.slots);
    hooks.mounting = mounting;
    const pipeline = new Pipeline(capture, { slots: plan.slots.join("+"), formats, mounting, optimise: SESSION_OPTIMISE }, devices);
    if (source) source.attach((t, acc, ori, arrivedAt) => pipeline.push(plan.phone, t, acc, ori, arrivedAt));
    if (relaySession) {
      const routes = { wristmotion: plan.watch || undefined, headphone: plan.head ? "H" : undefined, phone: plan.phone && !browserPhone ? plan.phone : undefined };
      relay = new RelayListener(relaySession.eventsUrl, routes, (slot, t, a, o, at) => pipeline.push(slot, t, a, o, at), (text) => { $("relay-state").textContent = text; });
      hooks.relay = relay;
    }
    startRun(pipeline, {
      clock: () => performance.timeOrigin + performance.now(),
      stop() { source?.stop(); relay?.close(); },
      label: "live",
    });
    $("start").hidden = true;
    $("stop").hidden = false;
    $("calibration").hidden = false;
    setMode("live");
    if (browserPhone) {
      setTimeout(() => {
        if (run?.label === "live" && (sensorStatus()?.slots.find((s) => s.slot === plan.phone)?.samples ?? 0) === 0) {
          showMessage("No motion events from this browser yet. On a computer there are none: try the replay below.", "info");
        }
      }, 3000);
    }
  } catch (error) {
    source?.stop();
    relay?.close();
    setMode("ready");
    showMessage(error.message);
  } finally {
    $("start").disabled = false;
  }
}

function countdown(seconds) {
  return new Promise((resolve) => {
    let left = seconds;
    const el = $("countdown");
    const tick = () => {
      el.textContent = left > 0 ? String(Math.ceil(left)) : "";
      if (left <= 0) return resolve();
      left -= 1;
      setTimeout(tick, 1000);
    };
    tick();
  });
}

async function onCalibrate(pose) {
  if (!run) return;
  clearMessage();
  const current = run;
  $("calibrate").disabled = $("tpose").disabled = true;
  setMode(pose === "tpose" ? "hold a T-pose" : pose === "seated" ? "sit still" : "stand still");
  await countdown(COUNTDOWN_S);
  try {
    if (run !== current) return;
    current.pipeline.calibrate(pose, Math.min(CALIBRATION_S, Math.max(COUNTDOWN_S, 0.5)));
    hooks.calibrated = true;
    resetPlayback(playback.speed);
    $("calibration-state").textContent = `calibrated (${pose === "tpose" ? "T-pose" : pose})`;
  } catch (error) {
    showMessage(`Calibration failed: ${error.message}`);
  } finally {
    $("calibrate").disabled = $("tpose").disabled = false;
    if (run === current) setMode(current.label);
  }
}

// ---------------------------------------------------------------------------------------------
// Replay

/** Test-time optimisation of every window, as `eval real` measures the page (docs/real-devices.md):
 *  with it a real phone and watch stand up, walk and turn far more often. Its cost, about 25 ms of
 *  one core per window natively (reports/optim-budget.md), comes every 0.8 s. */
const SESSION_OPTIMISE = { iterations: 5 };

/** How the phone sits in its pocket (the page's choice), for the session's calibration: a phone's
 *  heading comes from it. Other devices keep the library's usual mounting. */
function phoneMounting(slots) {
  return Object.fromEntries(slots.filter((slot) => slot === "LP" || slot === "RP").map((slot) => [slot, $("phone-mounting").value]));
}

function slotFor(kind) {
  if (kind === "phone") return $("phone-slot").value || "RP";
  if (kind === "wristmotion") return $("watch-slot").value || "LW";
  if (kind === "headphone") return "H";
  throw new Error(`no place for ${kind}`);
}

/** The calibration the last `seconds` of a recording give, held in `pose`: those seconds of its
 *  rows through a session of their own (the rows' orientations are the whole recording's filters'
 *  output, so the calibration holds from the recording's start). Throws the library's Error. */
function calibrationAtEnd(streams, used, options, { pose, seconds }) {
  const probe = new Pipeline(capture, options);
  try {
    const end = Math.min(...streams.map((s) => s.rows.at(-1).t));
    const rows = streams
      .flatMap((s, i) => s.rows.filter((row) => row.t >= end - seconds * 1000 - 500 && row.t <= end).map((row) => [used[i], row]))
      .sort((a, b) => a[1].t - b[1].t);
    for (const [slot, row] of rows) probe.push(slot, row.t, row.acc, row.ori);
    probe.calibrate(pose, seconds);
    return probe.calibration();
  } finally {
    probe.close();
  }
}

async function replay(streams, { speed, calibration, slots, mounting, description }) {
  stopRun();
  clearMessage();
  const used = slots ?? streams.map((s) => slotFor(s.kind));
  const dup = used.find((s, i) => used.indexOf(s) !== i);
  if (dup) throw new Error(`Two devices of the recording go to the ${SLOT_NAMES[dup]}: change the places above.`);
  const formats = Object.fromEntries(streams.map((s, i) => [used[i], s.format]));
  const devices = Object.fromEntries(streams.map((s, i) => [used[i], `${s.kind} (${s.file})`]));
  const options = { slots: used.join("+"), formats, mounting: mounting ?? phoneMounting(used), optimise: SESSION_OPTIMISE };
  const pipeline = new Pipeline(capture, options, devices);
  const slotOf = new Map(streams.map((s, i) => [s, used[i]]));
  const t0 = Math.max(...streams.map((s) => s.rows[0].t));
  let calibrated = !calibration;
  if (calibration?.atEnd) {
    // Held still at its end, the recording is calibrated there and captured from its start.
    calibrated = true;
    try {
      pipeline.restoreCalibration(calibrationAtEnd(streams, used, options, calibration));
      hooks.calibrated = true;
      $("calibration-state").textContent = `calibrated on the recording's end (${calibration.pose})`;
    } catch (error) {
      showMessage(`The recording's calibration failed (${error.message}); replaying uncalibrated.`, "info");
    }
  }
  let position = 0;
  const player = playStreams(streams, (s, row, arrivedAt) => {
    if (!calibrated && row.t >= calibration.atMs) {
      calibrated = true;
      try {
        pipeline.calibrate(calibration.pose, calibration.seconds);
        hooks.calibrated = true;
        resetPlayback(speed);
        $("calibration-state").textContent = `calibrated on the recording (${calibration.pose})`;
      } catch (error) {
        showMessage(`The recording's calibration failed (${error.message}); replaying uncalibrated.`, "info");
      }
    }
    if (row.t < t0 - 500) return; // a device that started long before the others
    pipeline.push(slotOf.get(s), row.t, row.acc, row.ori, arrivedAt);
  }, { speed, onProgress: (seconds) => { position = seconds; } });
  const r0 = Math.min(...streams.map((s) => s.rows[0].t));
  const current = startRun(pipeline, { clock: () => r0 + position * 1000, stop: () => player.stop(), speed, label: "replay" });
  hooks.replay = { description, duration: player.duration, done: false };
  $("stop-replay").hidden = false;
  setMode("replay");
  const finished = await player.done;
  if (run !== current) return;
  if (finished) {
    try {
      onFrames(pipeline.finish());
    } catch (error) {
      showMessage(`Replay: ${error.message}`);
    }
  }
  hooks.replay.done = true;
  renderStatus();
  setTimeout(() => { if (run === current) stopRun(); setMode("replay finished"); }, 1500);
}

async function onFiles(event) {
  const files = [...event.target.files];
  if (files.length === 0) return;
  try {
    const streams = await readSensorLoggerFiles(files, OrientationFilter);
    const [pose, held] = $("replay-calibration").value.split("-");
    const t0 = Math.max(...streams.map((s) => s.rows[0].t));
    const calibration = held === "end" ? { pose, atEnd: true, seconds: 2 } : { pose, atMs: t0 + 2050, seconds: 2 };
    await replay(streams, {
      speed: Number($("replay-speed").value),
      calibration: pose ? calibration : null,
      description: files.map((f) => f.name).join(", "),
    });
  } catch (error) {
    showMessage(`Could not replay ${files.map((f) => f.name).join(", ")}: ${error.message}`);
  } finally {
    event.target.value = "";
  }
}

async function onDemo() {
  try {
    const response = await fetch("demo/demo.json");
    if (!response.ok) throw new Error(`demo recording missing (HTTP ${response.status}); scripts/build-www makes it from data/sp-sw-har`);
    const demo = await response.json();
    const streams = demoStreams(demo, OrientationFilter);
    await replay(streams, {
      speed: Number($("replay-speed").value),
      calibration: demo.calibration,
      slots: demo.devices.map((d) => d.slot),
      mounting: demo.mounting,
      description: demo.name,
    });
  } catch (error) {
    showMessage(`Demo: ${error.message}`);
  }
}

// ---------------------------------------------------------------------------------------------
// Offline: the service worker precaches the shell, the package and three.js.

async function registerServiceWorker() {
  if (!("serviceWorker" in navigator)) return;
  try {
    await navigator.serviceWorker.register("sw.js");
    const state = await offlineReady();
    $("offline-state").textContent = state.complete ? "Works offline: the page, the model and the 3D view are stored on this device." : "";
  } catch (error) {
    $("offline-state").textContent = `Offline use unavailable (${error.message}).`;
  }
}

/** Asks the active service worker whether everything it precaches is cached. */
async function offlineReady() {
  const registration = await navigator.serviceWorker.ready;
  const worker = registration.active;
  return new Promise((resolve) => {
    const channel = new MessageChannel();
    channel.port1.onmessage = (event) => resolve(event.data);
    worker.postMessage({ type: "status" }, [channel.port2]);
  });
}

// ---------------------------------------------------------------------------------------------

async function boot() {
  try {
    // The view is optional: a missing WebGL (or three.js) must not stop capture.
    const { SkeletonView } = await import("./view.js");
    view = new SkeletonView($("view"));
    hooks.webgl = true;
  } catch (error) {
    $("view-fallback").hidden = false;
    $("view-fallback").textContent += ` (${error.message})`;
  }
  requestAnimationFrame(animate);
  // The offline table is built on first use (it is inside the package; this only parses it).
  let embedder = null;
  const offline = (text) => (embedder ??= new TextEmbedder()).embed(text);
  doing = new Doing($("doing"), (feature, source) => readDescription(run?.pipeline, feature, source), location.origin, offline, loadLoopEncoder);
  camera = new Camera($("camera"), (feature) => run?.pipeline.see(feature), (bytes) => new ImageEncoder(bytes));
  describer = new Describer($("description"), location.origin, (answer) => doing.described(answer));
  describer.check();
  $("start").addEventListener("click", onStart);
  $("stop").addEventListener("click", stopRun);
  $("stop-replay").addEventListener("click", stopRun);
  $("calibrate").addEventListener("click", () => onCalibrate($("calibration-pose").value));
  $("tpose").addEventListener("click", () => onCalibrate("tpose"));
  $("file").addEventListener("change", onFiles);
  $("demo").addEventListener("click", onDemo);
  $("copy-url").addEventListener("click", () => navigator.clipboard?.writeText($("push-url").textContent));
  $("phone-slot").addEventListener("change", () => { $("phone-source").disabled = !$("phone-slot").value; });
  try {
    await init();
    capture = new MotionCapture();
    doing.enable(capture.textWidth);
    camera.enable(capture.imageWidth);
    warmUp(capture);
    hooks.jointNames = jointNames();
    hooks.wasmReady = true;
    $("engine").textContent = "model ready";
    $("engine").dataset.state = "ready";
    $("start").disabled = false;
    setMode("ready");
  } catch (error) {
    $("engine").textContent = "model failed";
    $("engine").dataset.state = "error";
    setMode("error");
    showMessage(`The model could not be loaded: ${error.message}`);
  }
  registerServiceWorker();
}

/** One capture before Start: the first compiles the model's hot paths and grows the wasm heap
 * (a few hundred ms on a slow device), which would otherwise hold up the first sensor events. */
function warmUp(capture) {
  const frames = 64;
  const orientation = new Float32Array(frames * 4);
  for (let f = 0; f < frames; f++) orientation[f * 4 + 3] = 1;
  capture.captureWindow("RP", new Float32Array(frames * 3), orientation, 0).free();
}

window.ego4o = {
  get state() { return hooks.state; },
  get wasmReady() { return hooks.wasmReady; },
  get webgl() { return hooks.webgl; },
  get view() { return view; },
  get source() { return hooks.source; },
  get pushUrl() { return hooks.pushUrl; },
  get permission() { return hooks.permission; },
  get framesReceived() { return hooks.framesReceived; },
  get framesRendered() { return hooks.framesRendered; },
  get lastFrameAt() { return hooks.lastFrameAt; },
  get lastJoints() { return hooks.lastJoints && Array.from(hooks.lastJoints); },
  get calibrated() { return hooks.calibrated; },
  get mounting() { return hooks.mounting; },
  get replay() { return hooks.replay; },
  get relay() { const r = hooks.relay; return r && { messages: r.messages, samples: r.samples, dropped: r.dropped, lastSeq: r.lastSeq }; },
  get jointNames() { return hooks.jointNames; },
  get description() { return describer?.latest ?? null; },
  get descriptions() { return describer?.count ?? 0; },
  get loopEncoder() { return capture?.hasFeedbackEncoder ?? false; },
  get fedBack() { return doing?.fedBack ?? 0; },
  get cameraFrames() { return camera?.frames ?? 0; },
  get imageWidth() { return capture?.imageWidth; },
  latencies: hooks.latencies,
  stepMs: hooks.stepMs,
  errors: hooks.errors,
  wasm: hooks.wasm,
  sensorStatus,
  offlineReady,
  latencySummary: () => percentiles(hooks.latencies.map((l) => l.latencyMs)),
};
boot();
