// "What the head camera sees": frames from a camera (getUserMedia: a phone worn on the head or
// chest, its back camera) or a video file reach the encoder's image token, one per window. The
// image add-on (EfficientNet-Lite0, 6.9 MB, not inside the package) is fetched the first time a
// frame is wanted; each frame is cropped to its centre square, drawn at 224 x 224 and turned
// into its 5120-number feature in wasm. Shown only when the model reads images.

export const ADD_ON_URL = "addons/image-efficientnet-lite0.bin";

export class Camera {
  /**
   * @param form the #camera form (camera button, video file input, stop, state line, preview)
   * @param apply called with a Float32Array feature, or null for no frame
   * @param makeEncoder bytes => an ImageEncoder (the package's class)
   * @param everyMs how often a frame is taken (a window's hop: 800 ms)
   */
  constructor(form, apply, makeEncoder, everyMs = 800, addOnUrl = ADD_ON_URL) {
    this.form = form;
    this.apply = apply;
    this.makeEncoder = makeEncoder;
    this.everyMs = everyMs;
    this.addOnUrl = addOnUrl;
    this.encoder = null;
    this.video = form.querySelector("#camera-preview");
    this.canvas = document.createElement("canvas");
    this.canvas.width = this.canvas.height = 224;
    this.timer = null;
    this.stream = null;
    this.frames = 0; // frames given to the capture (read by tests)
    this.lastMs = null; // how long the newest frame's feature took
    this.feature = null; // what capture reads now (kept for the next run)
    form.querySelector("#camera-start").addEventListener("click", () => this.useCamera());
    form.querySelector("#camera-file").addEventListener("change", (event) => event.target.files[0] && this.useVideo(event.target.files[0]));
    form.querySelector("#camera-stop").addEventListener("click", () => this.stop("No frames: sensors (and text) only."));
  }

  /** Shows the form when the model reads `width`-number image features (undefined: no images). */
  enable(width) {
    this.form.hidden = width === undefined;
  }

  async useCamera() {
    if (!navigator.mediaDevices?.getUserMedia) return this.state("This browser gives no camera to pages (it needs https or localhost).");
    try {
      const stream = await navigator.mediaDevices.getUserMedia({ video: { facingMode: "environment", width: 640, height: 480 }, audio: false });
      await this.play(() => { this.video.srcObject = stream; }, stream);
    } catch (error) {
      this.state(`No camera: ${error.message}`);
    }
  }

  async useVideo(file) {
    await this.play(() => {
      this.video.srcObject = null;
      this.video.src = URL.createObjectURL(file);
      this.video.loop = true;
    }, null);
  }

  async play(attach, stream) {
    this.stop(null);
    try {
      this.state("Loading the image model…");
      this.encoder ??= await this.loadEncoder();
      this.stream = stream;
      attach();
      this.video.muted = true;
      this.video.hidden = false;
      await this.video.play();
      this.state("The model now sees a frame every window.");
      this.timer = setInterval(() => this.grab(), this.everyMs);
      this.grab();
    } catch (error) {
      this.stop(`No frames: ${error.message}`);
    }
  }

  async loadEncoder() {
    const response = await fetch(this.addOnUrl);
    if (!response.ok) throw new Error(`the image add-on is not served here (${response.status} for ${this.addOnUrl})`);
    return this.makeEncoder(new Uint8Array(await response.arrayBuffer()));
  }

  /** The video's centre square, drawn at the encoder's size, as the capture's next frame. */
  grab() {
    const { videoWidth: width, videoHeight: height } = this.video;
    if (!width || !height || this.video.readyState < 2) return;
    const side = Math.min(width, height);
    const context = this.canvas.getContext("2d", { willReadFrequently: true });
    context.drawImage(this.video, (width - side) / 2, (height - side) / 2, side, side, 0, 0, 224, 224);
    const started = performance.now();
    try {
      const feature = this.encoder.features(context.getImageData(0, 0, 224, 224));
      this.lastMs = performance.now() - started;
      this.apply(feature);
      this.feature = feature;
      this.frames++;
    } catch (error) {
      this.stop(`Frame not used: ${error.message}`);
    }
  }

  stop(message) {
    clearInterval(this.timer);
    this.timer = null;
    this.stream?.getTracks().forEach((track) => track.stop());
    this.stream = null;
    this.video.pause();
    this.video.removeAttribute("src");
    this.video.srcObject = null;
    this.video.hidden = true;
    if (this.feature) {
      this.feature = null;
      try {
        this.apply(null);
      } catch {
        // No run to take it back from.
      }
    }
    if (message) this.state(message);
  }

  state(text) {
    this.form.querySelector("#camera-state").textContent = text;
  }
}
