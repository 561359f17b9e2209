// Recordings to replay through the same session path as live sensors: a Sensor Logger export
// (a .zip of CSVs, or the CSVs themselves) or the built-in demo (a real sp-sw-har phone + watch
// recording, accelerometer with gravity and gyroscope, turned into orientation here with the
// package's OrientationFilter as a page would for such devices).
import { unzipSync, strFromU8 } from "fflate";
import { STREAMS } from "./relay.js";

/** The largest file (or file inside a zip) a replay reads: an hour of every sensor at 100 Hz is far less. */
const MAX_FILE_BYTES = 256 * 2 ** 20;

/** Parses CSV text with a header into { columns: name -> Float64Array }, rows. */
export function parseCsv(text, name = "CSV") {
  const lines = text.split(/\r?\n/).filter((l) => l.trim() !== "");
  if (lines.length < 2) throw new Error(`${name}: no rows`);
  const header = lines[0].split(",").map((h) => h.trim().replace(/^"|"$/g, ""));
  const columns = Object.fromEntries(header.map((h) => [h, new Float64Array(lines.length - 1)]));
  for (let r = 1; r < lines.length; r++) {
    const fields = lines[r].split(",");
    for (let c = 0; c < header.length; c++) columns[header[c]][r - 1] = Number(fields[c]);
  }
  return { columns, rows: lines.length - 1 };
}

const need = (table, names, file) => {
  const missing = names.filter((n) => !(n in table.columns));
  if (missing.length) throw new Error(`${file}: no column ${missing.join(", ")} (found ${Object.keys(table.columns).join(", ")})`);
};

/** The row of a sorted time column nearest `t` (ms), moving forward from `j`. */
function nearest(times, t, j) {
  while (j + 1 < times.length && Math.abs(times[j + 1] - t) <= Math.abs(times[j] - t)) j++;
  return j;
}

/**
 * Sensor Logger files (name -> text) to streams: [{ kind, file, format, rows: [{ t (ms), acc, ori }] }].
 * The phone: Accelerometer.csv (gravity removed) with Orientation.csv; without Orientation.csv,
 * TotalAcceleration.csv (or Accelerometer + Gravity) with Gyroscope.csv through `OrientationFilter`.
 */
export function sensorLoggerStreams(files, OrientationFilter) {
  const find = (pattern) => Object.keys(files).find((name) => pattern.test(name.split("/").pop()));
  const table = (name) => parseCsv(files[name], name);
  const ms = (c, i) => c.time[i] / 1e6;
  const streams = [];

  const accName = find(/^Accelerometer\.csv$/i);
  const oriName = find(/^Orientation\.csv$/i);
  if (accName && oriName) {
    const acc = table(accName);
    const ori = table(oriName);
    need(acc, ["time", "x", "y", "z"], accName);
    need(ori, ["time", "qx", "qy", "qz", "qw"], oriName);
    const a = acc.columns, o = ori.columns;
    const rows = [];
    const oTimes = Array.from(o.time, (v) => v / 1e6);
    let j = 0;
    for (let i = 0; i < acc.rows; i++) {
      const t = ms(a, i);
      // The orientation sample nearest in time (both are sorted).
      j = nearest(oTimes, t, j);
      if (Math.abs(ms(o, j) - t) > 100) continue;
      rows.push({ t, acc: [a.x[i], a.y[i], a.z[i]], ori: [o.qx[j], o.qy[j], o.qz[j], o.qw[j]] });
    }
    streams.push({ kind: "phone", file: `${accName} + ${oriName}`, format: STREAMS.phone.format, rows });
  }
  const totalName = find(/^TotalAcceleration\.csv$/i);
  const gravityName = find(/^Gravity\.csv$/i);
  const gyroName = find(/^Gyroscope\.csv$/i);
  if (!oriName && gyroName && (totalName || (accName && gravityName)) && OrientationFilter) {
    const gyro = table(gyroName);
    need(gyro, ["time", "x", "y", "z"], gyroName);
    const base = table(totalName ?? accName);
    need(base, ["time", "x", "y", "z"], totalName ?? accName);
    const gravity = totalName ? null : table(gravityName);
    if (gravity) need(gravity, ["time", "x", "y", "z"], gravityName);
    const times = (tb) => Array.from(tb.columns.time, (v) => v / 1e6);
    const [bt, gt, wt] = [times(base), gravity ? times(gravity) : null, times(gyro)];
    const filter = new OrientationFilter();
    const rows = [];
    let jg = 0, jw = 0;
    for (let i = 0; i < base.rows; i++) {
      const t = bt[i];
      const b = base.columns;
      let acc = [b.x[i], b.y[i], b.z[i]];
      if (gravity) {
        jg = nearest(gt, t, jg);
        acc = acc.map((v, k) => v + gravity.columns["xyz"[k]][jg]);
      }
      jw = nearest(wt, t, jw);
      const g = gyro.columns;
      if (!acc.every(Number.isFinite) || Math.abs(wt[jw] - t) > 100) continue;
      try {
        rows.push({ t, acc, ori: Array.from(filter.update(t, acc, [g.x[jw], g.y[jw], g.z[jw]])) });
      } catch { /* a zero first sample or a time going back: skip it */ }
    }
    filter.free();
    const file = totalName ? `${totalName} + ${gyroName}` : `${accName} + ${gravityName} + ${gyroName}`;
    streams.push({ kind: "phone", file, format: { includesGravity: true, orientation: "quaternion-xyzw" }, rows });
  }
  for (const [kind, pattern] of [["wristmotion", /^WristMotion\.csv$/i], ["headphone", /^Headphone(Motion)?\.csv$/i]]) {
    const name = find(pattern);
    if (!name) continue;
    const t = table(name);
    need(t, ["time", "accelerationX", "accelerationY", "accelerationZ", "quaternionW", "quaternionX", "quaternionY", "quaternionZ"], name);
    const c = t.columns;
    const rows = [];
    for (let i = 0; i < t.rows; i++) {
      rows.push({ t: ms(c, i), acc: [c.accelerationX[i], c.accelerationY[i], c.accelerationZ[i]], ori: [c.quaternionW[i], c.quaternionX[i], c.quaternionY[i], c.quaternionZ[i]] });
    }
    streams.push({ kind, file: name, format: STREAMS[kind].format, rows });
  }
  if (streams.length === 0) {
    throw new Error(`No motion found in ${Object.keys(files).join(", ") || "the files"}: a Sensor Logger export needs Accelerometer.csv + Orientation.csv (or TotalAcceleration.csv + Gyroscope.csv) for the phone, WristMotion.csv (watch) or Headphone.csv (AirPods).`);
  }
  for (const s of streams) {
    s.rows = s.rows.filter((r) => Number.isFinite(r.t) && r.acc.every(Number.isFinite) && r.ori.every(Number.isFinite));
    s.rows.sort((x, y) => x.t - y.t);
  }
  return streams.filter((s) => s.rows.length > 0);
}

/** Files chosen by the user (a .zip or .csv files) to Sensor Logger streams. */
export async function readSensorLoggerFiles(fileList, OrientationFilter) {
  const files = {};
  for (const file of fileList) {
    if (file.size > MAX_FILE_BYTES) throw new Error(`${file.name} is ${(file.size / 2 ** 20).toFixed(0)} MB; a recording to replay must be under ${MAX_FILE_BYTES / 2 ** 20} MB`);
    const bytes = new Uint8Array(await file.arrayBuffer());
    if (/\.zip$/i.test(file.name) || (bytes[0] === 0x50 && bytes[1] === 0x4b)) {
      let entries;
      const oversized = [];
      try {
        // A zip says how large each file unpacks to: a "zip bomb" is refused before it is unpacked.
        entries = unzipSync(bytes, {
          filter: (f) => {
            if (!/\.csv$/i.test(f.name)) return false;
            if (f.originalSize > MAX_FILE_BYTES) oversized.push(f.name);
            return f.originalSize <= MAX_FILE_BYTES;
          },
        });
      } catch (error) {
        throw new Error(`${file.name} is not a readable zip: ${error.message}`);
      }
      if (oversized.length) throw new Error(`${file.name}: ${oversized.join(", ")} would unpack to over ${MAX_FILE_BYTES / 2 ** 20} MB`);
      for (const [name, data] of Object.entries(entries)) files[name] = strFromU8(data);
    } else {
      files[file.name] = strFromU8(bytes);
    }
  }
  return sensorLoggerStreams(files, OrientationFilter);
}

/**
 * The demo (www/demo/*.json written by scripts/build-www from sp-sw-har): per device t (ms),
 * acc with gravity (m/s^2) and gyro (rad/s); orientation from OrientationFilter.
 */
export function demoStreams(demo, OrientationFilter) {
  return demo.devices.map((device) => {
    const filter = new OrientationFilter();
    const rows = [];
    for (let i = 0; i < device.t.length; i++) {
      const acc = device.acc.slice(i * 3, i * 3 + 3);
      const q = filter.update(device.t[i], acc, device.gyro.slice(i * 3, i * 3 + 3));
      rows.push({ t: device.t[i], acc, ori: Array.from(q) });
    }
    filter.free();
    return { kind: device.kind, file: demo.name, format: { includesGravity: true, orientation: "quaternion-xyzw" }, rows };
  });
}

/**
 * Plays streams into `push(stream, row, arrivedAt)` at `speed` x real time, on their own
 * timestamps. `onProgress(seconds)` each tick; resolves when done or stopped.
 */
export function playStreams(streams, push, { speed = 1, onProgress = () => {} } = {}) {
  const merged = streams.flatMap((s) => s.rows.map((row) => ({ s, row }))).sort((a, b) => a.row.t - b.row.t);
  const t0 = merged[0].row.t;
  const started = performance.now();
  let next = 0;
  let stopped = false;
  let timer;
  let finish;
  const done = new Promise((resolve) => {
    finish = resolve;
    const tick = () => {
      if (stopped) return resolve(false);
      const elapsed = (performance.now() - started) * speed;
      while (next < merged.length && merged[next].row.t - t0 <= elapsed) {
        push(merged[next].s, merged[next].row, performance.now());
        next++;
      }
      onProgress(elapsed / 1000);
      if (next >= merged.length) return resolve(true);
      timer = setTimeout(tick, 5);
    };
    tick();
  });
  return { done, stop() { stopped = true; clearTimeout(timer); finish(false); }, duration: (merged.at(-1).row.t - t0) / 1000 };
}
