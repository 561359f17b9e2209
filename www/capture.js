// One capture session with the bookkeeping the page and its test need: samples in (from any
// source, each with the moment it reached the page), step() on a timer, frames out with the
// event that made them final.
//
// Latency: a frame is final once the 64-frame window ending `lagFrames` frames after it has been
// captured, and that window's last frame (at origin + index x 50 ms) is resampled only when every
// worn device has a sample at or after that time. The sample that arrived last among those
// first-samples-after is "the event the frames needed"; its arrival time (performance.now()
// domain: event.timeStamp for browser events, the message's arrival for relayed ones) is kept
// with the frames so the view can measure event-to-frame latency when it draws them.

export const MOTION_FPS = 20;
const FRAME_MS = 1000 / MOTION_FPS;
const DEFAULT_LAG = 16;
const DEFAULT_HOP = 16;
const WINDOW_FRAMES = 64;
/** Arrival records kept per slot, ms of sample time. */
const KEEP_MS = 15000;

export class Pipeline {
  /**
   * @param capture a MotionCapture
   * @param options the startSession options ({ slots, formats, ... })
   * @param devices slot -> a short description for the status table
   */
  constructor(capture, options, devices = {}) {
    this.options = options;
    this.session = capture.startSession(options);
    this.slots = options.slots.split("+");
    this.devices = devices;
    this.lag = options.lagFrames ?? DEFAULT_LAG;
    this.hop = options.hopFrames ?? DEFAULT_HOP;
    // The frame whose resampling completes the next window (for stepping as soon as it can).
    this.nextEnd = WINDOW_FRAMES - 1;
    this.first = new Map(); // slot -> first sample time
    this.last = new Map(); // slot -> last sample time pushed
    this.arrivals = new Map(this.slots.map((s) => [s, { t: [], at: [] }]));
    this.origin = null;
    this.pushErrors = 0;
    this.lastPushError = "";
    this.stepMs = [];
    this.closed = false;
  }

  /** One sample in the slot's format at `timeMs` (the session's clock), arrived at `arrivedAt`. */
  push(slot, timeMs, acceleration, orientation, arrivedAt = performance.now()) {
    if (this.closed) return false;
    const last = this.last.get(slot);
    if (last !== undefined && timeMs < last) return false; // a late sample from a resynced clock
    try {
      this.session.push(slot, timeMs, acceleration, orientation);
    } catch (error) {
      this.pushErrors++;
      this.lastPushError = error.message;
      return false;
    }
    if (!this.first.has(slot)) this.first.set(slot, timeMs);
    this.last.set(slot, timeMs);
    const record = this.arrivals.get(slot);
    record.t.push(timeMs);
    record.at.push(arrivedAt);
    if (record.t.length > 4096 && timeMs - record.t[0] > KEEP_MS) {
      const cut = record.t.findIndex((t) => t >= timeMs - KEEP_MS);
      record.t.splice(0, cut);
      record.at.splice(0, cut);
    }
    if (this.origin === null && this.slots.every((s) => this.first.has(s))) {
      this.origin = Math.max(...this.slots.map((s) => this.first.get(s)));
    }
    this.onPushed?.();
    return true;
  }

  /** A description's sentence feature (Float32Array of 384) for the windows from now on; null: sensors only. */
  describe(feature) {
    if (!this.closed) this.session.describe(feature);
  }

  /** As describe, for a description the server generated from this session's codes (the loop). */
  feedBack(feature) {
    if (!this.closed) this.session.feedBack(feature);
  }

  /** A camera frame's image feature (Float32Array of 5120) for the windows from now on; null: none. */
  see(feature) {
    if (!this.closed) this.session.see(feature);
  }

  /** Captures what is complete; returns { joints, frames, firstFrame, neededAt, stepMs } or null. */
  step() {
    if (this.closed) return null;
    const started = performance.now();
    const out = this.session.step();
    return this.collect(out, started, false);
  }

  /** The end of a recording: every frame still held. */
  finish() {
    const started = performance.now();
    const out = this.session.finish();
    return this.collect(out, started, true);
  }

  collect(out, started, final) {
    const frames = out.frames;
    const result = frames === 0 ? null : {
      frames,
      firstFrame: out.firstFrame,
      joints: out.joints,
      windows: out.windows,
      // The newest window's part codes, what a description is made from.
      codes: out.codes,
      stepMs: 0,
      // finish() gives out frames no window end was waited for: no latency to measure.
      neededAt: null,
      neededSlot: null,
    };
    if (result && !final) {
      const needed = this.neededEvent(out.firstFrame + frames - 1 + this.lag);
      if (needed) [result.neededAt, result.neededSlot] = [needed.at, needed.slot];
    }
    out.free();
    const ms = performance.now() - started;
    if (result) {
      result.stepMs = ms;
      this.stepMs.push(ms);
      this.nextEnd = result.firstFrame + frames - 1 + this.lag + this.hop;
    }
    return result;
  }

  /** True when every device has a sample at or after the end of the next window: step() now. */
  ready() {
    if (this.origin === null || this.closed) return false;
    const time = this.origin + this.nextEnd * FRAME_MS;
    return this.slots.every((s) => (this.last.get(s) ?? -Infinity) >= time);
  }

  /** { at, slot }: the arrival of the sample that let frame `index` be resampled (see the top). */
  neededEvent(index) {
    if (this.origin === null) return null;
    const time = this.origin + index * FRAME_MS;
    let latest = null;
    for (const slot of this.slots) {
      const { t, at } = this.arrivals.get(slot);
      // First sample at or after `time` (binary search).
      let lo = 0, hi = t.length;
      while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if (t[mid] < time) lo = mid + 1; else hi = mid;
      }
      if (lo === t.length) return null;
      if (latest === null || at[lo] > latest.at) latest = { at: at[lo], slot };
    }
    return latest;
  }

  /** Calibration over the last `seconds`: "standing", "seated" or "tpose". Throws the library's Error. */
  calibrate(pose, seconds, facingDegrees) {
    const call = { standing: "calibrateStanding", seated: "calibrateSeated", tpose: "calibrateTPose" }[pose];
    if (!call) throw new Error(`unknown calibration pose '${pose}'`);
    this.session[call](seconds, facingDegrees ?? undefined);
    this.restartMotion();
  }

  /** The calibration in use, to carry to another Pipeline of the same devices; undefined before any. */
  calibration() {
    return this.session.calibration();
  }

  /** Calibrates with another Pipeline's calibration. Throws the library's Error. */
  restoreCalibration(calibration) {
    this.session.restoreCalibration(calibration);
    this.restartMotion();
  }

  /** After a calibration the motion restarts at the newest sample (the session's origin: the
   *  latest last sample); with none yet, from when every device has one. */
  restartMotion() {
    this.origin = this.last.size > 0 ? Math.max(...this.slots.map((s) => this.last.get(s) ?? -Infinity)) : null;
    this.nextEnd = WINDOW_FRAMES - 1;
  }

  status() {
    const s = this.session.status();
    return { ...s, pushErrors: this.pushErrors, lastPushError: this.lastPushError };
  }

  close() {
    if (this.closed) return;
    this.closed = true;
    this.session.free();
  }
}

/** Median and 95th percentile (nearest rank) of numbers. */
export function percentiles(values) {
  if (values.length === 0) return { count: 0, median: null, p95: null };
  const sorted = [...values].sort((a, b) => a - b);
  const rank = (p) => sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(p * sorted.length) - 1))];
  return { count: sorted.length, median: rank(0.5), p95: rank(0.95), max: sorted.at(-1) };
}
