// "What are you doing?": a typed description, or the server's descriptions fed back, reaches the
// encoder's text token. The page never downloads a text model: the server's POST /api/embed-text
// turns the text into its 384-number sentence feature (MiniLM's), and a description from
// /api/describe carries its own. Without the server, the package's offline table (TextEmbedder,
// distilled from MiniLM, cosine 0.8-0.9 to it) reads the text instead, and says so. The feedback
// switch first loads the loop's own encoder (an add-on served beside the page, fine-tuned on
// generated descriptions: the package's encoder captures slightly worse with them than without);
// fed-back descriptions go to it, typed ones to the package's. Shown only when the model reads text.

export class Doing {
  /**
   * @param form the #doing form (text box, submit, "sensors only", feedback switch, state line)
   * @param apply called with a Float32Array feature (or null for the sensors alone) and its
   *   source, "typed" or "described"
   * @param offline text => Float32Array without the server (throws on a text it cannot read)
   * @param loadLoop async () => loads the loop's encoder (throws when it cannot)
   */
  constructor(form, apply, base = location.origin, offline = null, loadLoop = async () => {}) {
    this.form = form;
    this.apply = apply;
    this.base = base;
    this.offline = offline;
    this.loadLoop = loadLoop;
    this.feature = null; // what capture reads now (kept for the next run)
    this.source = null; // "typed" or "described"
    this.loopReady = false; // the loop's encoder is loaded
    this.fedBack = 0; // descriptions fed back so far
    form.querySelector("#feedback").addEventListener("change", (event) => this.switched(event.target.checked));
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      this.typed(form.querySelector("#doing-text").value);
    });
    form.querySelector("#doing-clear").addEventListener("click", () => this.set(null, null, "Sensors only."));
  }

  /** Shows the form when the model reads `width`-number features (undefined: it reads no text). */
  enable(width) {
    this.form.hidden = width === undefined;
  }

  get feedback() {
    return this.form.querySelector("#feedback").checked && this.loopReady;
  }

  /** The feedback switch: on loads the loop's encoder first; off takes a fed-back description back. */
  async switched(on) {
    if (!on) {
      if (this.source === "described") this.set(null, null, "Sensors only: descriptions are no longer fed back.");
      return;
    }
    if (this.loopReady) return this.state("Descriptions are fed back into the capture.");
    this.state("Loading the loop's encoder…");
    try {
      await this.loadLoop();
      this.loopReady = true;
      this.state("Descriptions are fed back into the capture (to the encoder fine-tuned on them).");
    } catch (error) {
      this.form.querySelector("#feedback").checked = false;
      this.state(`Not fed back: ${error.message}`);
    }
  }

  async typed(text) {
    const trimmed = text.trim();
    if (!trimmed) return this.set(null, null, "Sensors only.");
    this.state("Reading it…");
    try {
      const response = await fetch(new URL("/api/embed-text", this.base), {
        method: "POST",
        headers: { "content-type": "application/json" },
        body: JSON.stringify({ text: trimmed }),
      });
      const answer = await response.json();
      if (!response.ok) return this.state(`Not read: ${answer.error}`);
      this.set(Float32Array.from(answer.feature), "typed", `The model now reads "${trimmed}".`);
    } catch {
      this.offlineRead(trimmed);
    }
  }

  /** The package's own table, when the server is unreachable. */
  offlineRead(text) {
    if (!this.offline) {
      return this.state("Reading a description needs the server, which is unreachable; capture goes on with the sensors.");
    }
    try {
      this.set(this.offline(text), "typed", `The model now reads "${text}" (offline table: the server is unreachable).`);
    } catch (error) {
      this.state(`Not read offline: ${error.message}`);
    }
  }

  /** A description from the server: fed back when the switch is on and nothing was typed. */
  described(answer) {
    if (!this.feedback || this.source === "typed" || !answer?.feature) return;
    if (this.set(Float32Array.from(answer.feature), "described", `Fed back: "${answer.text}".`)) this.fedBack++;
  }

  /** True when capture took the feature. */
  set(feature, source, message) {
    try {
      this.apply(feature, source);
      this.feature = feature;
      this.source = source;
      this.state(message);
      return true;
    } catch (error) {
      this.state(`Not used: ${error.message}`);
      return false;
    }
  }

  state(text) {
    this.form.querySelector("#doing-state").textContent = text;
  }
}
