// Descriptions of the latest captured window, from the server's POST /api/describe. Only the
// window's part codes leave the device (96 small numbers), never sensor data. One request at a
// time: codes that arrive meanwhile replace each other, and the newest goes next. Where the
// server cannot describe (offline, or a server without the language model) the line says so
// plainly and capture goes on.

const MIN_INTERVAL_MS = 4000;
const UNREACHABLE = "Descriptions need the server, which is unreachable (offline?); capture works without it.";

export class Describer {
  /** @param element where the description is shown */
  constructor(element, base = location.origin, onDescribed = () => {}) {
    this.element = element;
    this.base = base;
    this.onDescribed = onDescribed;
    this.model = null;
    this.pending = null;
    this.busy = false;
    this.lastAt = -Infinity;
    this.latest = null; // { text, facts, feature, model, ms }
    this.count = 0;
  }

  /** Asks the server whether it describes; shows the answer. */
  async check() {
    try {
      const health = await fetch(new URL("/health", this.base), { cache: "no-store" }).then((r) => r.json());
      this.model = health.describe ?? null;
      this.show(this.model ? "Descriptions of your motion appear here while you move." : "This server does not describe motion (no language model loaded); capture works without it.", this.model ? "idle" : "off");
    } catch {
      this.model = null;
      this.show(UNREACHABLE, "off");
    }
    return this.model !== null;
  }

  /** The codes of a newly captured window (a Uint32Array or array). */
  offer(codes) {
    if (!this.model || !codes || codes.length === 0) return;
    this.pending = Array.from(codes);
    this.next();
  }

  async next() {
    if (this.busy || !this.pending) return;
    const wait = this.lastAt + MIN_INTERVAL_MS - performance.now();
    if (wait > 0) {
      setTimeout(() => this.next(), wait);
      return;
    }
    const codes = this.pending;
    this.pending = null;
    this.busy = true;
    this.lastAt = performance.now();
    try {
      const response = await fetch(new URL("/api/describe", this.base), {
        method: "POST",
        headers: { "content-type": "application/json" },
        body: JSON.stringify({ windows: [codes] }),
      });
      const answer = await response.json();
      if (response.ok) {
        this.latest = answer;
        this.count++;
        this.show(answer.text, "live");
        this.onDescribed(answer);
      } else if (response.status !== 429) {
        this.show(`No description: ${answer.error}`, "off");
      }
    } catch {
      this.show(UNREACHABLE, "off");
    } finally {
      this.busy = false;
      if (this.pending) this.next();
    }
  }

  show(text, state) {
    this.element.textContent = text;
    this.element.dataset.state = state;
  }
}
