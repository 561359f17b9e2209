// The PWA in a real browser (Debian's Chromium through playwright-core), served by the real server
// binary (target/release/serve). A real sp-sw-har recording is replayed live: the phone as
// devicemotion + deviceorientation events dispatched in the page at its ~100 Hz (orientation from
// the package's OrientationFilter, as Euler angles the way DeviceOrientationEvent gives them),
// the watch as Sensor Logger "wristmotion" pushes posted from Node to the server's push URL. It
// checks that the skeleton updates with finite joints, that the status shows the rates sent and
// the relayed watch samples, that no console error happens, that a Sensor Logger zip replays,
// that a refused permission shows its message, and that with the server stopped and the network
// off a reload still runs the page, the wasm and the skeleton (service worker). It measures
// event-to-frame latency and writes pwa.{json,md,png} into reports/ (or $EGO4O_REPORTS).
//
// Usage: node tests/browser/pwa.mjs [--server target/release/serve] [--execution s01_01]
//        [--chromium /usr/bin/chromium]
// Needs: scripts/build-www, scripts/build-wasm (pkg/), the serve binary
// (cargo build --release -p ego4o-server), data/sp-sw-har (scripts/unpack-data).
// Exit status: 0 all passed, 1 a check failed, 2 something it needs is missing.
import { chromium } from "playwright-core";
import { zipSync, strToU8 } from "fflate";
import { spawn, execFileSync } from "node:child_process";
import { existsSync, readFileSync, mkdirSync, statSync } from "node:fs";
import net from "node:net";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { writeReport, REPORT_JSON, REPORTS_DIR } from "./report.mjs";
import { readSpSwHar, spSwHarFile, spSwHarPhoneMounting } from "../../scripts/sp-sw-har.mjs";

const root = fileURLToPath(new URL("../..", import.meta.url));
const argv = process.argv.slice(2);
const arg = (name, fallback) => (argv.includes(name) ? argv[argv.indexOf(name) + 1] : fallback);
const SERVER = path.resolve(root, arg("--server", "target/release/serve"));
const CHROMIUM = arg("--chromium", "/usr/bin/chromium");
const EXECUTION = arg("--execution", "s01_01");
const DATA = path.join(root, "data/sp-sw-har/DATA");
const SCREENSHOT = path.join(REPORTS_DIR, "pwa.png");
const STILL_MS = 4500; // held still before the recording: calibration over 1.0 to 4.0 s
const CALIBRATE_AT_MS = 1000;
const WATCH_PUSH_MS = 100; // Sensor Logger's push period in this test
/** The session's default maxGapMs: a longer interval between samples is a hole. */
const MAX_GAP_MS = 250;
/** The session keeps about this much of each device's stream, over which it shows the rate. */
const RATE_SPAN_MS = 5000;
const G = 9.80665;

// ---------------------------------------------------------------------------------------------
// Checks

const checks = [];
function check(name, ok, detail = "") {
  checks.push({ name, ok: Boolean(ok), detail });
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? `: ${detail}` : ""}`);
  return Boolean(ok);
}
function missing(what) {
  console.error(`tests/browser/pwa.mjs cannot run: ${what}`);
  process.exit(2);
}

for (const [file, how] of [
  [CHROMIUM, "apt-get install -y chromium"],
  [SERVER, "cargo build --release -p ego4o-server"],
  [path.join(root, "pkg/ego4o.js"), "scripts/build-wasm"],
  [path.join(root, "pkg/ego4o_bg.wasm"), "scripts/build-wasm"],
  [path.join(root, "www/vendor/three/three.module.js"), "scripts/build-www"],
  [spSwHarFile(DATA, EXECUTION, "sp"), "scripts/unpack-data"],
]) if (!existsSync(file)) missing(`${path.relative(root, file) || file} is missing (${how})`);

// ---------------------------------------------------------------------------------------------
// The server

async function freePort() {
  return new Promise((resolve, reject) => {
    const server = net.createServer();
    server.once("error", reject);
    server.listen(0, "127.0.0.1", () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

/** Starts the server on `port` (a free one unless given: a restart keeps the page's origin). */
async function startServer(port) {
  port ??= await freePort();
  const base = `http://127.0.0.1:${port}`;
  // Descriptions on one thread and one worker: the page's real-time replay keeps the other core.
  const env = { ...process.env, CANDLE_NUM_THREADS: "1" };
  const proc = spawn(SERVER, ["--addr", `127.0.0.1:${port}`, "--www", "www", "--pkg", "pkg", "--describe-workers", "1"], { cwd: root, env, stdio: ["ignore", "pipe", "pipe"] });
  let log = "";
  proc.stdout.on("data", (d) => { log += d; });
  proc.stderr.on("data", (d) => { log += d; });
  const exited = new Promise((resolve) => proc.once("exit", (code, signal) => resolve({ code, signal })));
  for (let i = 0; i < 300; i++) {
    const ended = await Promise.race([exited, new Promise((r) => setTimeout(r, 100, null))]);
    if (ended) missing(`the server exited (${JSON.stringify(ended)}): ${log.slice(-2000)}`);
    try {
      const response = await fetch(`${base}/health`);
      if (response.ok) return { proc, base, exited, log: () => log };
    } catch { /* not yet listening */ }
  }
  proc.kill("SIGKILL");
  missing(`the server did not answer /health within 30 s: ${log.slice(-2000)}`);
}

async function stopServer(server) {
  server.proc.kill("SIGTERM");
  const done = await Promise.race([server.exited, new Promise((r) => setTimeout(r, 5000, null))]);
  if (!done) {
    server.proc.kill("SIGKILL");
    await server.exited;
  }
}

// ---------------------------------------------------------------------------------------------
// The recording: rows re-timed evenly over the recording's span (its timestamps are the
// delivery batches of the phone's OS; the sensors sampled at a steady ~100 Hz).

function readDevice(file) {
  let rows;
  try {
    rows = readSpSwHar(file);
  } catch (error) {
    missing(error.message);
  }
  const t = rows.map((row) => row.t);
  return {
    acc: rows.map((row) => row.acc),
    gyro: rows.map((row) => row.gyro),
    dt: (t.at(-1) - t[0]) / (t.length - 1),
    span: t.at(-1) - t[0],
  };
}

const recording = {
  name: `sp-sw-har ${EXECUTION}`,
  phone: readDevice(spSwHarFile(DATA, EXECUTION, "sp")),
  watch: readDevice(spSwHarFile(DATA, EXECUTION, "sw")),
};
recording.seconds = Math.min(recording.phone.span, recording.watch.span) / 1000;
/** Whether the frames the package gave out cover the recording (at 20 fps, 80% of it). */
const coversRecording = (framesGivenOut) => framesGivenOut >= 0.8 * recording.seconds * 20;

// ---------------------------------------------------------------------------------------------
// In the page: orientation from the package's OrientationFilter; the phone's as
// DeviceOrientationEvent angles, the watch's as Sensor Logger wristmotion values.

/** Runs in the page: prepares the events; returns the watch's wristmotion values. */
function preparePage({ phone, watch, G }) {
  const { OrientationFilter } = window.ego4o.wasm;
  const matrix = (q) => {
    const n = Math.hypot(...q);
    const [x, y, z, w] = q.map((v) => v / n);
    return [
    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ];
  };
  // R = Rz(alpha) Rx(beta) Ry(gamma), gamma in [-90, 90) as the spec gives it.
  const euler = (q) => {
    const R = matrix(q);
    const s = R[2][2] < 0 ? -1 : 1;
    const cb = s * Math.hypot(R[0][1], R[1][1]);
    const deg = 180 / Math.PI;
    const alpha = Math.atan2(-R[0][1] * s, R[1][1] * s) * deg;
    return [(alpha + 360) % 360, Math.atan2(R[2][1], cb) * deg, Math.atan2(-R[2][0] * s, R[2][2] * s) * deg];
  };
  const orientations = (device) => {
    const filter = new OrientationFilter();
    const out = device.acc.map((acc, i) => Array.from(filter.update(i * device.dt, acc, device.gyro[i])));
    filter.free();
    return out;
  };
  // Round trip of the Euler conversion against the quaternion, so the test checks itself.
  const compose = ([a, b, g]) => {
    const r = Math.PI / 180;
    const [ca, sa, cb, sb, cg, sg] = [Math.cos(a * r), Math.sin(a * r), Math.cos(b * r), Math.sin(b * r), Math.cos(g * r), Math.sin(g * r)];
    return [[ca * cg - sa * sb * sg, -sa * cb, ca * sg + sa * sb * cg], [sa * cg + ca * sb * sg, ca * cb, sa * sg - ca * sb * cg], [-cb * sg, sb, cb * cg]];
  };
  const phoneQ = orientations(phone);
  let eulerError = 0;
  const events = phoneQ.map((q, i) => {
    const e = euler(q);
    const R = matrix(q), C = compose(e);
    for (let a = 0; a < 3; a++) for (let b = 0; b < 3; b++) eulerError = Math.max(eulerError, Math.abs(R[a][b] - C[a][b]));
    const [gx, gy, gz] = phone.gyro[i].map((v) => (v * 180) / Math.PI);
    return { acc: phone.acc[i], euler: e, rate: { alpha: gz, beta: gx, gamma: gy } };
  });
  window.__test = { events, dt: phone.dt, stamps: [], done: false };
  const watchValues = orientations(watch).map(([x, y, z, w], i) => {
    const R = matrix([x, y, z, w]);
    // Gravity in the device frame is R^T (0, 0, g); Sensor Logger gives the rest, in g.
    const user = watch.acc[i].map((a, k) => (a - G * R[2][k]) / G);
    const rate = watch.gyro[i];
    return {
      accelerationX: user[0], accelerationY: user[1], accelerationZ: user[2],
      gravityX: R[2][0], gravityY: R[2][1], gravityZ: R[2][2],
      rotationRateX: rate[0], rotationRateY: rate[1], rotationRateZ: rate[2],
      quaternionW: w, quaternionX: x, quaternionY: y, quaternionZ: z,
    };
  });
  return { eulerError, watchValues };
}

/** Runs in the page: dispatches the phone's events on schedule from epoch `startEpoch`. */
function dispatchPage({ startEpoch, stillMs }) {
  const test = window.__test;
  const start = startEpoch - performance.timeOrigin;
  const total = Math.floor(stillMs / test.dt) + test.events.length;
  let next = 0;
  const fire = (e) => {
    window.dispatchEvent(new DeviceOrientationEvent("deviceorientation", { alpha: e.euler[0], beta: e.euler[1], gamma: e.euler[2], absolute: false }));
    const motion = new DeviceMotionEvent("devicemotion", {
      accelerationIncludingGravity: { x: e.acc[0], y: e.acc[1], z: e.acc[2] },
      rotationRate: e.rate,
      interval: test.dt,
    });
    window.dispatchEvent(motion);
    test.stamps.push(motion.timeStamp);
  };
  const still = Math.floor(stillMs / test.dt);
  // One event a task, the reading due now, as Chromium's sensor polling delivers them: readings
  // due while the page was busy are lost, not queued (so a starved page sees fewer events and,
  // past the gap limit, holes).
  const tick = () => {
    const now = performance.now() - start;
    if (next < total && next * test.dt <= now) {
      next = Math.min(total - 1, Math.max(next, Math.floor(now / test.dt)));
      fire(next < still ? test.events[0] : test.events[next - still]);
      next++;
    }
    if (next >= total) return void (test.done = true);
    setTimeout(tick, next * test.dt <= performance.now() - start ? 0 : 2);
  };
  setTimeout(tick, Math.max(0, start - performance.now()));
}

/** The phone's stream as dispatched (event timeStamps): rates overall and recently, holes. */
function phoneStream(stamps) {
  const rate = (from) => ((stamps.length - from - 1) * 1000) / (stamps.at(-1) - stamps[from]);
  const recent = stamps.findIndex((t) => t >= stamps.at(-1) - RATE_SPAN_MS);
  const intervals = stamps.slice(1).map((t, i) => t - stamps[i]);
  return {
    dispatched: stamps.length,
    rateHz: rate(0),
    recentRateHz: rate(recent),
    holes: intervals.filter((d) => d > MAX_GAP_MS).length,
    near: intervals.map((d, i) => [Math.round(stamps[i] - stamps[0]), Math.round(d)]).filter(([, d]) => d > 0.8 * MAX_GAP_MS),
    longestMs: Math.max(...intervals),
  };
}

/** Node: posts the watch's samples to the push URL as Sensor Logger would, every WATCH_PUSH_MS. */
async function postWatch(pushUrl, values, dt, startEpoch, stillMs) {
  const still = Math.floor(stillMs / dt);
  const total = still + values.length;
  let next = 0, messageId = 0, posted = 0, failures = 0;
  const postStarted = [];
  while (next < total) {
    const wait = startEpoch + next * dt + WATCH_PUSH_MS - Date.now();
    if (wait > 0) await new Promise((r) => setTimeout(r, Math.min(wait, WATCH_PUSH_MS)));
    const now = Date.now() - startEpoch;
    const payload = [];
    while (next < total && next * dt <= now) {
      const time = Math.round((startEpoch + next * dt) * 1e6); // ns since the epoch
      payload.push({ name: "wristmotion", time, values: values[next < still ? 0 : next - still] });
      next++;
    }
    if (payload.length === 0) continue;
    postStarted.push(Date.now());
    const response = await fetch(pushUrl, {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ messageId: messageId++, sessionId: "pwa-test", deviceId: "pwa-test-watch", payload }),
    }).catch((e) => ({ ok: false, status: e.message }));
    if (response.ok) posted += payload.length; else failures++;
  }
  return { posted, failures, messages: messageId, rateHz: 1000 / dt };
}

// ---------------------------------------------------------------------------------------------

const report = {
  event_to_frame_ms_median: null,
  event_to_frame_ms_p95: null,
  offline_reload: false,
  relay: null,
  relay_note: "relay load test not run by tests/browser/pwa.mjs (scripts/pwa-report runs it)",
  environment: {
    date: new Date().toISOString(),
    browser: execFileSync(CHROMIUM, ["--version"], { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] }).trim(),
    playwright: JSON.parse(readFileSync(path.join(root, "node_modules/playwright-core/package.json"), "utf8")).version,
    node: process.version,
    cpus: os.cpus().length,
    cpu: os.cpus()[0]?.model ?? "?",
  },
  recording: { name: recording.name, seconds: +recording.seconds.toFixed(1), phone_rows: recording.phone.acc.length, watch_rows: recording.watch.acc.length, still_before_ms: STILL_MS, watch_push_every_ms: WATCH_PUSH_MS },
};

const launchArgs = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"];
let server = await startServer();
const browser = await chromium.launch({ executablePath: CHROMIUM, args: launchArgs });
const consoleErrors = [];
/** Console errors and uncaught exceptions of `page`, labelled with phase() at the time. */
const watchConsole = (page, phase) => {
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push({ phase: phase(), text: m.text() }); });
  page.on("pageerror", (e) => consoleErrors.push({ phase: phase(), text: `pageerror: ${e.message}` }));
};

try {
  // ----- 1. Live: phone events in the page + watch through the relay ------------------------
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  await context.grantPermissions(["accelerometer", "gyroscope", "magnetometer"], { origin: server.base });
  // The iOS permission path, granted.
  await context.addInitScript(() => {
    window.__asked = 0;
    for (const type of [window.DeviceMotionEvent, window.DeviceOrientationEvent]) {
      if (type) type.requestPermission = async () => { window.__asked++; return "granted"; };
    }
  });
  const page = await context.newPage();
  let phase = "live";
  watchConsole(page, () => phase);
  await page.goto(`${server.base}/`);
  await page.waitForFunction(() => window.ego4o?.wasmReady || window.ego4o?.state === "error", null, { timeout: 120000 });
  check("the wasm package loads (embedded weights)", await page.evaluate(() => window.ego4o.wasmReady), await page.evaluate(() => window.ego4o.errors.join("; ")));
  check("WebGL view created", await page.evaluate(() => window.ego4o.webgl));
  // The image add-on is served beside the page (not in the package); the camera form shows only
  // for a model that reads images.
  const camera = await page.evaluate(async () => {
    const response = await fetch("addons/image-efficientnet-lite0.bin");
    return { status: response.status, bytes: (await response.arrayBuffer()).byteLength, shown: !document.getElementById("camera").hidden, imageWidth: window.ego4o.imageWidth ?? null };
  });
  const addOnBytes = statSync(path.join(root, "weights/image-efficientnet-lite0.bin")).size;
  check("the image add-on is served; the camera form shows only for a model that reads images", camera.status === 200 && camera.bytes === addOnBytes && camera.shown === (camera.imageWidth !== null), JSON.stringify(camera));
  // The feedback switch loads the loop's own encoder (an add-on beside the page) before anything
  // is fed back.
  await page.check("#feedback");
  await page.waitForFunction(() => window.ego4o.loopEncoder || /Not fed back/.test(document.getElementById("doing-state").textContent), null, { timeout: 60000 }).catch(() => {});
  const loop = await page.evaluate(() => ({ loaded: window.ego4o.loopEncoder, state: document.getElementById("doing-state").textContent }));
  check("the feedback switch loads the loop's encoder", loop.loaded && /fed back into the capture/.test(loop.state), JSON.stringify(loop));
  await page.selectOption("#phone-slot", "RP");
  await page.selectOption("#phone-source", "browser");
  await page.selectOption("#watch-slot", "LW");
  // How the recording's phone sat in the pocket (executions_info.csv), as its wearer would say.
  const phoneMounting = spSwHarPhoneMounting(DATA, EXECUTION);
  await page.selectOption("#phone-mounting", phoneMounting);
  await page.click("#start");
  await page.waitForFunction(() => window.ego4o.state === "live" || window.ego4o.errors.length > 0, null, { timeout: 30000 });
  const started = await page.evaluate(() => ({ state: window.ego4o.state, asked: window.__asked, permission: window.ego4o.permission, source: window.ego4o.source, pushUrl: window.ego4o.pushUrl, shown: document.getElementById("push-url").textContent, errors: window.ego4o.errors, mounting: window.ego4o.mounting }));
  check("Start goes live", started.state === "live", JSON.stringify(started));
  check("how the phone sits in the pocket reaches the session", started.mounting?.RP === phoneMounting && Object.keys(started.mounting).length === 1, JSON.stringify(started.mounting));
  check("the iOS permission requests were made from the tap and granted", started.asked === 2 && started.permission === "granted", `${started.asked} requests, ${started.permission}`);
  check("no Generic Sensor here: devicemotion + deviceorientation", started.source === "devicemotion + deviceorientation", started.source);
  check("the push URL is absolute and shown", /^http:\/\/127\.0\.0\.1:\d+\/api\/push\/\S+$/.test(started.pushUrl ?? "") && started.shown === started.pushUrl, started.pushUrl);

  const prepared = await page.evaluate(preparePage, { phone: recording.phone, watch: recording.watch, G });
  check("the test's Euler conversion matches its quaternions", prepared.eulerError < 1e-6, `max matrix error ${prepared.eulerError.toExponential(1)}`);
  const startEpoch = Date.now() + 800;
  await page.evaluate(dispatchPage, { startEpoch, stillMs: STILL_MS });
  const watchPosting = postWatch(started.pushUrl, prepared.watchValues, recording.watch.dt, startEpoch, STILL_MS);
  // Guided calibration, seated (the recording starts seated), while both devices are held still.
  await new Promise((r) => setTimeout(r, startEpoch + CALIBRATE_AT_MS - Date.now()));
  await page.selectOption("#calibration-pose", "seated");
  await page.click("#calibrate");
  // Frames rendered must keep growing while the recording plays.
  const rendered = [];
  const endAt = startEpoch + STILL_MS + recording.seconds * 1000 + 1500;
  const screenshotAt = startEpoch + STILL_MS + recording.seconds * 700;
  let screenshot = false;
  let typed = false;
  while (Date.now() < endAt) {
    await new Promise((r) => setTimeout(r, 2000));
    rendered.push(await page.evaluate(() => window.ego4o.framesRendered));
    // Once a description has been fed back (or by the screenshot), what the person says they are
    // doing reaches the capture instead (the server embeds the text).
    if (!typed && (Date.now() >= screenshotAt || (await page.evaluate(() => window.ego4o.fedBack)) > 0)) {
      typed = true;
      await page.fill("#doing-text", "sits on a chair, then stands up");
      await page.click("#doing button[type=submit]");
    }
    if (!screenshot && Date.now() >= screenshotAt) {
      // Mid-recording, while both devices stream.
      screenshot = true;
      mkdirSync(path.dirname(SCREENSHOT), { recursive: true });
      await page.evaluate(() => window.scrollTo(0, 0));
      await page.screenshot({ path: SCREENSHOT, fullPage: true });
    }
  }
  const posted = await watchPosting;
  await page.waitForFunction(() => window.__test.done, null, { timeout: 20000 });
  const live = await page.evaluate(() => ({
    status: window.ego4o.sensorStatus(),
    table: [...document.querySelectorAll("#sensor-rows tr")].map((tr) => [...tr.cells].map((td) => td.textContent)),
    framesRendered: window.ego4o.framesRendered,
    framesReceived: window.ego4o.framesReceived,
    joints: window.ego4o.lastJoints,
    calibrated: window.ego4o.calibrated,
    calibrationText: document.getElementById("calibration-state").textContent,
    latencies: window.ego4o.latencies,
    stepMs: window.ego4o.stepMs,
    relay: window.ego4o.relay,
    relayState: document.getElementById("relay-state").textContent,
    marks: performance.getEntriesByName("ego4o-frame").length,
    stamps: window.__test.stamps,
    errors: window.ego4o.errors,
    description: window.ego4o.description,
    descriptions: window.ego4o.descriptions,
    fedBack: window.ego4o.fedBack,
    descriptionShown: document.getElementById("description").textContent,
    doingShown: !document.getElementById("doing").hidden,
    doingState: document.getElementById("doing-state").textContent,
  }));
  live.sent = phoneStream(live.stamps);
  const phoneRow = live.status?.slots.find((s) => s.slot === "RP");
  const watchRow = live.status?.slots.find((s) => s.slot === "LW");
  const grows = rendered.slice(1).filter((n, i) => n > rendered[i]).length;
  check("calibration (seated, after the countdown) succeeded", live.calibrated && live.status?.calibrated, `${live.calibrationText}; ${live.errors.join("; ")}`);
  check("the skeleton keeps updating", live.framesRendered > 100 && grows >= rendered.length - 3, `frames rendered every 2 s: ${rendered.join(", ")}`);
  check("frames given out cover the recording", coversRecording(live.framesReceived), `${live.framesReceived} frames for ${recording.seconds.toFixed(1)} s`);
  check("the last drawn joints are 22 finite points", Array.isArray(live.joints) && live.joints.length === 66 && live.joints.every(Number.isFinite));
  check("performance marks for drawn frames", live.marks > 0, `${live.marks} marks`);
  check("phone rate shown near the rate sent", phoneRow && Math.abs(phoneRow.rateHz - live.sent.recentRateHz) / live.sent.recentRateHz < 0.2, `sent ${live.sent.recentRateHz.toFixed(1)} Hz over the last ${RATE_SPAN_MS / 1000} s (${live.sent.rateHz.toFixed(1)} Hz overall), shown ${phoneRow?.rateHz.toFixed(1)} Hz`);
  check("the watch's relayed samples reached the page", watchRow && watchRow.samples >= 0.9 * posted.posted && live.relay?.samples > 0, `posted ${posted.posted} in ${posted.messages} pushes (${posted.failures} failed), page got ${live.relay?.samples} (${live.relay?.dropped} dropped), status ${watchRow?.samples}`);
  check("watch rate shown near the rate sent", watchRow && Math.abs(watchRow.rateHz - posted.rateHz) / posted.rateHz < 0.2, `sent ${posted.rateHz.toFixed(1)} Hz, shown ${watchRow?.rateHz.toFixed(1)} Hz`);
  check("a description of the replayed motion appears under the skeleton", live.descriptions >= 1 && live.description?.text?.length > 0 && live.descriptionShown === live.description.text, `${live.descriptions} descriptions, shown ${JSON.stringify(live.descriptionShown)}`);
  check("a description the server generated is fed back to the loop's encoder", live.fedBack >= 1, `${live.fedBack} fed back of ${live.descriptions} descriptions`);
  check("a typed description reaches the capture", live.doingShown && /now reads/.test(live.doingState), `form shown: ${live.doingShown}; ${JSON.stringify(live.doingState)}`);
  report.description = live.description && { text: live.description.text, model: live.description.model, ms: live.description.ms, descriptions: live.descriptions };
  check("the status table shows both devices", live.table.length === 2 && live.table.every((r) => Number(r[2]) > 0), JSON.stringify(live.table));
  // Events are stamped when the page dispatches them: a page starved of CPU makes real holes in
  // what it receives. The session must report exactly those, and refuse nothing.
  check("every hole in the phone stream is reported, and nothing else; no refused samples", live.status?.gaps === live.sent.holes && live.status?.pushErrors === 0, `${live.status?.gaps} gaps for ${live.sent.holes} holes over ${MAX_GAP_MS} ms in the events dispatched (longest interval ${live.sent.longestMs.toFixed(0)} ms; [at, ms] over ${0.8 * MAX_GAP_MS}: ${JSON.stringify(live.sent.near)}), ${live.status?.pushErrors} refused ${live.status?.lastPushError}`);
  const latencyValues = live.latencies.map((l) => l.latencyMs).sort((a, b) => a - b);
  const pick = (p) => latencyValues[Math.min(latencyValues.length - 1, Math.max(0, Math.ceil(p * latencyValues.length) - 1))];
  const steps = [...live.stepMs].sort((a, b) => a - b);
  const pickStep = (p) => steps[Math.min(steps.length - 1, Math.max(0, Math.ceil(p * steps.length) - 1))];
  check("latency measured on enough batches", latencyValues.length >= 8, `${latencyValues.length} batches`);
  report.event_to_frame_ms_median = latencyValues.length ? +pick(0.5).toFixed(1) : null;
  report.event_to_frame_ms_p95 = latencyValues.length ? +pick(0.95).toFixed(1) : null;
  report.latency = {
    definition: "per batch of frames that one step() gives out: from the arrival in the page of the sensor sample that completed the window those frames needed (the latest, over the worn devices, of each device's first sample at or after the window's last frame time; a phone sample's arrival is its devicemotion event's timeStamp, a watch sample's the arrival of its relay message) to performance.now() right after the requestAnimationFrame callback that drew the batch's first frame. It includes waiting for step(), the model, the 20 fps playback queue and the draw; it leaves out the motion delay the session has by design (a frame is final 16 frames = 0.8 s after its time) and, for the watch, the relay hop (see relay).",
    batches: latencyValues.length,
    needed_relayed: live.latencies.filter((l) => l.neededSlot === "LW").length,
    max_ms: latencyValues.length ? +latencyValues.at(-1).toFixed(1) : null,
    step_ms_median: steps.length ? +pickStep(0.5).toFixed(1) : null,
    step_ms_p95: steps.length ? +pickStep(0.95).toFixed(1) : null,
    design_delay_ms: 800,
  };
  report.live = {
    phone_rate_sent_hz: +live.sent.rateHz.toFixed(1),
    phone_rate_sent_recent_hz: +live.sent.recentRateHz.toFixed(1),
    phone_rate_shown_hz: phoneRow ? +phoneRow.rateHz.toFixed(1) : null,
    phone_events: live.sent.dispatched,
    phone_holes: live.sent.holes,
    phone_longest_interval_ms: +live.sent.longestMs.toFixed(1),
    watch_rate_sent_hz: +posted.rateHz.toFixed(1),
    watch_rate_shown_hz: watchRow ? +watchRow.rateHz.toFixed(1) : null,
    watch_samples: watchRow?.samples ?? 0,
    watch_pushes: posted.messages,
    frames_received: live.framesReceived,
    frames_rendered: live.framesRendered,
    windows: live.status?.windows,
    gaps: live.status?.gaps,
  };

  // ----- 1b. The relay restarts mid-stream: the page says its session is gone ----------------
  phase = "restart";
  const restartedOn = new URL(server.base).port;
  await stopServer(server);
  server = await startServer(restartedOn);
  const restartPattern = "no longer has this session";
  await page.waitForFunction((text) => document.getElementById("relay-state").textContent.includes(text), restartPattern, { timeout: 30000 }).catch(() => {});
  const relayAfterRestart = await page.evaluate(() => document.getElementById("relay-state").textContent);
  check("after a relay restart the page says its session is gone and how to go on", relayAfterRestart.includes(restartPattern) && relayAfterRestart.includes("Start again"), relayAfterRestart);

  // ----- 2. Replay of a Sensor Logger export (.zip of CSVs) ----------------------------------
  phase = "import";
  await page.click("#stop");
  const zip = sensorLoggerZip(prepared.watchValues);
  await page.selectOption("#replay-speed", "4");
  await page.selectOption("#replay-calibration", "standing");
  const before = await page.evaluate(() => window.ego4o.framesRendered);
  await page.setInputFiles("#file", { name: "2026-12-14_10-00-00.zip", mimeType: "application/zip", buffer: Buffer.from(zip) });
  await page.waitForFunction(() => window.ego4o.replay?.done, null, { timeout: 60000 }).catch(() => {});
  const imported = await page.evaluate((b) => ({ replay: window.ego4o.replay, status: window.ego4o.sensorStatus(), drawn: window.ego4o.framesRendered - b, errors: window.ego4o.errors, message: document.getElementById("message").hidden ? "" : document.getElementById("message").textContent }), before);
  report.import_zip = { ok: Boolean(imported.replay?.done && imported.drawn > 20), frames_drawn: imported.drawn, slots: imported.status?.slots.map((s) => `${s.slot}:${s.samples}`).join(" ") };
  check("a Sensor Logger zip (Accelerometer, Orientation, WristMotion) replays", report.import_zip.ok, `${imported.drawn} frames drawn, ${report.import_zip.slots ?? "-"}, ${imported.message}`);
  // The same export calibrated over its last 2 s instead, captured from its start.
  await page.selectOption("#replay-calibration", "standing-end");
  const atEnd = "2026-12-14_10-05-00.zip";
  await page.setInputFiles("#file", { name: atEnd, mimeType: "application/zip", buffer: Buffer.from(zip) });
  await page.waitForFunction((name) => window.ego4o.replay?.description === name && window.ego4o.replay.done, atEnd, { timeout: 60000 }).catch(() => {});
  const endCalibrated = await page.evaluate(() => ({ state: document.getElementById("calibration-state").textContent, done: window.ego4o.replay?.done, message: document.getElementById("message").hidden ? "" : document.getElementById("message").textContent }));
  check("a recording calibrated at its end replays calibrated", endCalibrated.done && endCalibrated.state.includes("recording's end"), `${endCalibrated.state}; ${endCalibrated.message}`);

  // ----- 3. Permission refused (iOS) ---------------------------------------------------------
  phase = "permission";
  report.permission_denied_message = true;
  for (const [label, stub, expect] of [
    ["'denied'", () => { DeviceMotionEvent.requestPermission = async () => "denied"; DeviceOrientationEvent.requestPermission = async () => "denied"; }, /denied/i],
    ["NotAllowedError", () => { DeviceMotionEvent.requestPermission = async () => { throw new DOMException("not from a gesture", "NotAllowedError"); }; DeviceOrientationEvent.requestPermission = DeviceMotionEvent.requestPermission; }, /NotAllowedError/],
  ]) {
    const refused = await browser.newContext();
    await refused.addInitScript(stub);
    const p = await refused.newPage();
    watchConsole(p, () => `permission ${label}`);
    await p.goto(`${server.base}/`);
    await p.waitForFunction(() => window.ego4o?.wasmReady, null, { timeout: 120000 });
    await p.click("#start");
    await p.waitForSelector("#message:not([hidden])", { timeout: 10000 }).catch(() => {});
    const shown = await p.evaluate(() => ({ text: document.getElementById("message").hidden ? "" : document.getElementById("message").textContent, permission: window.ego4o.permission, state: window.ego4o.state }));
    const ok = expect.test(shown.text) && shown.permission === "denied" && shown.state !== "live";
    report.permission_denied_message &&= ok;
    check(`a refused permission (${label}) shows a clear message`, ok, shown.text.split("\n")[0]);
    await refused.close();
  }

  // ----- 4. Offline: server stopped, network off, reload --------------------------------------
  phase = "offline";
  const stored = await page.evaluate(async () => {
    const state = await window.ego4o.offlineReady();
    return { ...state, controlled: Boolean(navigator.serviceWorker.controller) };
  });
  check("the service worker precached the shell, the package and three.js", stored.complete && stored.controlled, JSON.stringify(stored));
  await stopServer(server);
  server = null;
  await context.setOffline(true);
  const offlineErrorsBefore = consoleErrors.length;
  let offline = { loaded: false };
  try {
    await page.reload({ waitUntil: "load", timeout: 60000 });
    await page.waitForFunction(() => window.ego4o?.wasmReady || window.ego4o?.state === "error", null, { timeout: 120000 });
    await page.selectOption("#phone-slot", "RP");
    await page.selectOption("#phone-source", "browser");
    await page.selectOption("#watch-slot", "");
    await page.click("#start");
    await page.waitForFunction(() => window.ego4o.state === "live", null, { timeout: 30000 });
    // Without the server the package's own table reads what the person types.
    await page.fill("#doing-text", "a person walks forward slowly");
    await page.click("#doing button[type=submit]");
    // The phone alone, the whole recording (no calibration): also the phone-only latency.
    await page.evaluate(preparePage, { phone: recording.phone, watch: { ...recording.watch, acc: recording.watch.acc.slice(0, 10), gyro: recording.watch.gyro.slice(0, 10) }, G });
    await page.evaluate(dispatchPage, { startEpoch: Date.now() + 200, stillMs: 0 });
    await page.waitForFunction(() => window.__test.done, null, { timeout: recording.seconds * 1000 + 30000 });
    await new Promise((r) => setTimeout(r, 1500));
    offline = await page.evaluate(() => ({ loaded: true, wasm: window.ego4o.wasmReady, frames: window.ego4o.framesRendered, framesReceived: window.ego4o.framesReceived, title: document.title, joints: window.ego4o.lastJoints, latencies: window.ego4o.latencies.map((l) => l.latencyMs), status: window.ego4o.sensorStatus(), stamps: window.__test.stamps, doingState: document.getElementById("doing-state").textContent, description: { text: document.getElementById("description").textContent, state: document.getElementById("description").dataset.state } }));
    offline.sent = phoneStream(offline.stamps).rateHz;
    const values = [...offline.latencies].sort((a, b) => a - b);
    const at = (p) => values[Math.min(values.length - 1, Math.max(0, Math.ceil(p * values.length) - 1))];
    report.latency_phone_only = { median_ms: values.length ? +at(0.5).toFixed(1) : null, p95_ms: values.length ? +at(0.95).toFixed(1) : null, batches: values.length, phone_rate_sent_hz: +offline.sent.toFixed(1), phone_rate_shown_hz: +(offline.status?.slots[0].rateHz ?? 0).toFixed(1), note: "offline run, the phone alone, uncalibrated: the needed event is always a devicemotion event" };
  } catch (error) {
    offline.error = error.message;
  }
  report.offline_reload = Boolean(offline.loaded && offline.wasm && offline.frames > 0 && offline.joints?.every(Number.isFinite));
  check("offline, the page says descriptions need the unreachable server", offline.description?.state === "off" && /unreachable/.test(offline.description?.text ?? ""), JSON.stringify(offline.description));
  check("offline, a typed description is read by the package's own table", /now reads .*offline table/.test(offline.doingState ?? ""), JSON.stringify(offline.doingState));
  check("offline reload: the page, the wasm and the skeleton still run", report.offline_reload, JSON.stringify({ loaded: offline.loaded, wasm: offline.wasm, frames: offline.frames, error: offline.error }));
  // Frames the package gave out, as online: a slow machine's headless browser draws fewer.
  check("offline, the phone alone: frames cover the recording", coversRecording(offline.framesReceived), `${offline.framesReceived} frames given out for ${recording.seconds.toFixed(1)} s (${offline.frames} drawn)`);
  report.offline_console_errors = consoleErrors.slice(offlineErrorsBefore).map((e) => e.text);
  await context.close();
} finally {
  await browser.close().catch(() => {});
  if (server) await stopServer(server);
}

// Console errors while online fail the test; offline, failed network loads are expected.
// A stopped server and a refused event stream are logged by the browser itself: expected there.
const onlineErrors = consoleErrors.filter((e) => e.phase !== "offline" && e.phase !== "restart");
report.restart_console_errors = consoleErrors.filter((e) => e.phase === "restart").map((e) => e.text);
report.console_errors = onlineErrors.map((e) => `${e.phase}: ${e.text}`);
check("no console errors", onlineErrors.length === 0, onlineErrors.map((e) => `${e.phase}: ${e.text}`).join(" | "));
report.checks = checks;
report.passed = checks.every((c) => c.ok);
writeReport(report);
console.log(`\nevent to frame: median ${report.event_to_frame_ms_median} ms, p95 ${report.event_to_frame_ms_p95} ms; offline reload ${report.offline_reload}`);
console.log(`wrote ${REPORT_JSON}, pwa.md and ${SCREENSHOT}`);
console.log(report.passed ? "all checks passed" : `${checks.filter((c) => !c.ok).length} checks failed`);
process.exit(report.passed ? 0 : 1);

// ---------------------------------------------------------------------------------------------

/** A Sensor Logger style export of the same recording: phone Accelerometer (gravity removed) +
 *  Orientation, watch WristMotion; columns in Sensor Logger's order (z, y, x first). */
function sensorLoggerZip(watchValues) {
  const t0 = Date.UTC(2026, 11, 14, 10) * 1e6;
  const rows = (n, dt, f) => Array.from({ length: n }, (_, i) => f(i, Math.round(t0 + i * dt * 1e6), (i * dt) / 1000).join(",")).join("\n");
  const w = watchValues;
  // The phone: the watch's converted stream reused as a phone (m/s^2, qx..qw), enough to replay.
  const accelerometer = "time,seconds_elapsed,z,y,x\n" + rows(w.length, recording.watch.dt, (i, t, s) => [t, s, w[i].accelerationZ * G, w[i].accelerationY * G, w[i].accelerationX * G]);
  const orientation = "time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw\n" + rows(w.length, recording.watch.dt, (i, t, s) => [t, s, w[i].quaternionZ, w[i].quaternionY, w[i].quaternionX, w[i].quaternionW, 0, 0, 0]);
  const keys = ["rotationRateX", "rotationRateY", "rotationRateZ", "gravityX", "gravityY", "gravityZ", "accelerationX", "accelerationY", "accelerationZ", "quaternionW", "quaternionX", "quaternionY", "quaternionZ"];
  const wrist = `time,seconds_elapsed,${keys.join(",")}\n` + rows(w.length, recording.watch.dt, (i, t, s) => [t, s, ...keys.map((k) => w[i][k])]);
  return zipSync({
    "Accelerometer.csv": strToU8(accelerometer),
    "Orientation.csv": strToU8(orientation),
    "WristMotion.csv": strToU8(wrist),
    "Metadata.csv": strToU8("version,device name\n1,test\n"),
  });
}
