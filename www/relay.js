// Sensor Logger's "HTTP Push" through this site's relay: POST /api/sessions gives a push URL for
// the app and an event stream for the page; each event is one push ({messageId, sessionId,
// deviceId, payload: [{name, time (ns), values}]}, plus "seq").
//
// Clocks: Sensor Logger stamps samples with the phone's clock (ns since the epoch), the page with
// its own. Each push's newest sample is taken to have reached the page no sooner than it was
// taken, so the running minimum of (arrival - sample time) maps the app's clock onto the page's;
// a sample that the mapping would place before one already given is dropped.

/** Sensor Logger streams by their payload name, and the session format of each. */
export const STREAMS = {
  // Apple Watch: user acceleration in g (gravity removed), device frame; quaternion w, x, y, z.
  wristmotion: { format: { accelerationUnit: "g", accelerationFrame: "device", includesGravity: false, orientation: "quaternion-wxyz" } },
  // AirPods: the same fields as the watch.
  headphone: { format: { accelerationUnit: "g", accelerationFrame: "device", includesGravity: false, orientation: "quaternion-wxyz" } },
  // The phone itself: accelerometer (m/s^2, gravity removed) paired with orientation (qx..qw).
  phone: { format: { accelerationUnit: "m/s2", accelerationFrame: "device", includesGravity: false, orientation: "quaternion-xyzw" } },
};

/** The furthest a relayed sample's clock may be from the page's. */
const MAX_CLOCK_SKEW_MS = 3600 * 1000;

const num = (v) => (typeof v === "number" ? v : Number(v));

/** [acceleration, orientation] of a wristmotion / headphone entry's values, or null. */
export function motionValues(values) {
  const acc = [values.accelerationX, values.accelerationY, values.accelerationZ].map(num);
  const q = [values.quaternionW, values.quaternionX, values.quaternionY, values.quaternionZ].map(num);
  return acc.every(Number.isFinite) && q.every(Number.isFinite) ? [acc, q] : null;
}

export async function createRelaySession(base = location.origin) {
  const response = await fetch(new URL("/api/sessions", base), { method: "POST", headers: { "content-type": "application/json" }, body: "{}" });
  if (!response.ok) throw new Error(`the relay refused a session: HTTP ${response.status}`);
  const session = await response.json();
  if (!session.push || !session.events) throw new Error("the relay's answer has no push or events URL");
  return { id: session.id, pushUrl: new URL(session.push, base).href, eventsUrl: new URL(session.events, base).href };
}

export class RelayListener {
  /**
   * @param eventsUrl the page's event stream
   * @param routes { wristmotion: slot, headphone: slot, phone: slot } (absent = ignored)
   * @param onSample (slot, timeMs, acceleration, orientation, arrivedAt)
   * @param onState (text) for the page
   */
  constructor(eventsUrl, routes, onSample, onState = () => {}) {
    this.routes = routes;
    this.onSample = onSample;
    this.onState = onState;
    this.offset = new Map(); // deviceId -> page ms minus app ms
    this.lastGiven = new Map(); // slot -> last time given
    this.orientation = new Map(); // deviceId -> latest phone orientation [qx, qy, qz, qw]
    this.messages = 0;
    this.samples = 0;
    this.dropped = 0;
    this.lastSeq = null;
    this.source = new EventSource(eventsUrl);
    this.source.addEventListener("open", () => onState("connected, waiting for Sensor Logger"));
    // EventSource reconnects by itself (resuming after Last-Event-ID); it gives up only when the
    // relay refuses the stream, which after a restart or a 10-minute silence means the session is gone.
    this.source.addEventListener("error", () =>
      onState(this.source.readyState === EventSource.CLOSED ? "the relay no longer has this session (restarted, or no push for 10 minutes): press Start again for a new push URL" : "reconnecting…"));
    this.source.addEventListener("message", (event) => this.message(event));
    // The relay keeps a bounded backlog per session: a page that fell behind is told so.
    this.source.addEventListener("lagged", (event) => {
      let skipped = "some";
      try { skipped = JSON.parse(event.data).skipped; } catch { /* keep "some" */ }
      onState(`fell behind: the relay skipped ${skipped} pushes`);
    });
  }

  message(event) {
    const arrivedAt = performance.now();
    let push;
    try {
      push = JSON.parse(event.data);
    } catch {
      return;
    }
    if (!Array.isArray(push.payload)) return;
    this.messages++;
    this.lastSeq = push.seq ?? this.lastSeq;
    const device = String(push.deviceId ?? "");
    let entries = push.payload
      .map((e) => ({ name: String(e.name ?? "").toLowerCase(), ms: num(e.time) / 1e6, values: e.values ?? {} }))
      .filter((e) => Number.isFinite(e.ms))
      .sort((a, b) => a.ms - b.ms);
    const pageNow = performance.timeOrigin + arrivedAt;
    // A phone's clock is within seconds of the page's: a sample stamped hours away is a fault or
    // a hostile push, and taken into the clock mapping it would make every later sample look old.
    const plausible = entries.filter((e) => Math.abs(e.ms - pageNow) <= MAX_CLOCK_SKEW_MS);
    this.dropped += entries.length - plausible.length;
    entries = plausible;
    if (entries.length === 0) return;
    const newest = entries.at(-1).ms;
    const seen = this.offset.get(device);
    const offset = seen === undefined ? pageNow - newest : Math.min(seen, pageNow - newest);
    this.offset.set(device, offset);
    for (const entry of entries) {
      let slot, sample;
      if (entry.name === "wristmotion" || entry.name === "headphone") {
        slot = this.routes[entry.name];
        sample = slot && motionValues(entry.values);
      } else if (entry.name === "orientation") {
        const q = [entry.values.qx, entry.values.qy, entry.values.qz, entry.values.qw].map(num);
        if (q.every(Number.isFinite)) this.orientation.set(device, q);
        continue;
      } else if (entry.name === "accelerometer") {
        slot = this.routes.phone;
        const q = this.orientation.get(device);
        const acc = [entry.values.x, entry.values.y, entry.values.z].map(num);
        sample = slot && q && acc.every(Number.isFinite) ? [acc, q] : null;
      }
      if (!slot || !sample) continue;
      const time = entry.ms + offset;
      const last = this.lastGiven.get(slot);
      if (last !== undefined && time < last) {
        this.dropped++;
        continue;
      }
      this.lastGiven.set(slot, time);
      this.samples++;
      this.onSample(slot, time, sample[0], sample[1], arrivedAt);
    }
    this.onState(`receiving: ${this.messages} pushes, ${this.samples} samples`);
  }

  close() {
    this.source.close();
  }
}
