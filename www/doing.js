// "What are you doing?": a typed description, or the server's descriptions fed back, reaches the
// encoder's text token. The page never downloads a text model: the server's POST /api/embed-text
// turns the text into its 384-number sentence feature (MiniLM's), and a description from
// /api/describe carries its own. Without the server, the package's offline table (TextEmbedder,
// distilled from MiniLM, cosine 0.8-0.9 to it) reads the text instead, and says so. Shown only
// when the model reads text.

export class Doing {
  /**
   * @param form the #doing form (text box, submit, "sensors only", feedback switch, state line)
   * @param apply called with a Float32Array feature, or null for the sensors alone
   * @param offline text => Float32Array without the server (throws on a text it cannot read)
   */
  constructor(form, apply, base = location.origin, offline = null) {
    this.form = form;
    this.apply = apply;
    this.base = base;
    this.offline = offline;
    this.feature = null; // what capture reads now (kept for the next run)
    this.source = null; // "typed" or "described"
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
    return this.form.querySelector("#feedback").checked;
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
    this.set(Float32Array.from(answer.feature), "described", `Fed back: "${answer.text}".`);
  }

  set(feature, source, message) {
    try {
      this.apply(feature);
      this.feature = feature;
      this.source = source;
      this.state(message);
    } catch (error) {
      this.state(`Not used: ${error.message}`);
    }
  }

  state(text) {
    this.form.querySelector("#doing-state").textContent = text;
  }
}
