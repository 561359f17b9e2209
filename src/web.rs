//! The only `wasm_bindgen` surface: thin wrappers that take bytes and typed arrays from JS and
//! return typed arrays or a `JsError`. Nothing here fetches: the weights are the ones embedded in
//! the package (feature `embedded-weights`) or bytes the page hands over.

use std::borrow::Cow;
use std::cell::RefCell;
use std::rc::Rc;

use js_sys::{Array, Float32Array, Float64Array, Uint32Array};
use wasm_bindgen::prelude::*;

use crate::capture::session::{CaptureSession, DescriptionSource, Pose, SessionCalibration, SessionConfig, SessionModels, SessionOutput};
use crate::capture::{CaptureModel, Pipeline, WindowContext};
use crate::image::{Frame, ImageEncoder, PixelLayout};
use crate::motion::skeleton::{JOINT_COUNT, JOINT_NAMES};
use crate::motion::window::MOTION_FPS;
use crate::optimise::refine::MAX_ITERATIONS;
use crate::optimise::{OptimiseOptions, Stop};
use crate::prior::VqVaeBundle;
use crate::sensors::{ImuWindow, Slot};
use crate::text::StaticTextEncoder;
use crate::weights::fnv1a64;

fn js_error(error: crate::Error) -> JsError {
    JsError::new(&error.to_string())
}

/// The most values one array argument may hold: a window of three slots is 64 x 3 x 9.
const MAX_ARRAY_VALUES: u32 = 1 << 20;

/// The values of a typed array or an array of numbers, checked in Rust: anything else (an object
/// with a length, a string) would otherwise reach wasm-bindgen's glue, which traps on it.
fn numbers_of(value: &JsValue, name: &str) -> Result<Vec<f64>, JsError> {
    let too_long = |length: u32| JsError::new(&format!("{name} holds {length} values, more than {MAX_ARRAY_VALUES}"));
    if let Some(typed) = value.dyn_ref::<Float32Array>() {
        return if typed.length() > MAX_ARRAY_VALUES { Err(too_long(typed.length())) } else { Ok(typed.to_vec().into_iter().map(f64::from).collect()) };
    }
    if let Some(typed) = value.dyn_ref::<Float64Array>() {
        return if typed.length() > MAX_ARRAY_VALUES { Err(too_long(typed.length())) } else { Ok(typed.to_vec()) };
    }
    if let Some(typed) = value.dyn_ref::<Uint32Array>() {
        return if typed.length() > MAX_ARRAY_VALUES { Err(too_long(typed.length())) } else { Ok(typed.to_vec().into_iter().map(f64::from).collect()) };
    }
    let Some(array) = value.dyn_ref::<Array>() else {
        return Err(JsError::new(&format!("{name} must be a Float32Array or an array of numbers")));
    };
    if array.length() > MAX_ARRAY_VALUES {
        return Err(too_long(array.length()));
    }
    array
        .iter()
        .map(|item| item.as_f64().ok_or_else(|| JsError::new(&format!("{name} holds something that is not a number"))))
        .collect()
}

/// The bytes of a `Uint8Array` (or an `ArrayBuffer`), refusing anything else before the glue.
fn bytes_of(value: &JsValue, name: &str) -> Result<Vec<u8>, JsError> {
    if let Some(bytes) = value.dyn_ref::<js_sys::Uint8Array>() {
        return Ok(bytes.to_vec());
    }
    if let Some(buffer) = value.dyn_ref::<js_sys::ArrayBuffer>() {
        return Ok(js_sys::Uint8Array::new(buffer).to_vec());
    }
    Err(JsError::new(&format!("{name} must be a Uint8Array of a weight file's bytes")))
}

/// [`bytes_of`], or `None` for `null` or `undefined`.
fn optional_bytes(value: &JsValue, name: &str) -> Result<Option<Vec<u8>>, JsError> {
    (!value.is_null_or_undefined()).then(|| bytes_of(value, name)).transpose()
}

/// [`numbers_of`] as f32 (non-finite values pass: the library names them).
fn floats_of(value: &JsValue, name: &str) -> Result<Vec<f32>, JsError> {
    Ok(numbers_of(value, name)?.into_iter().map(|v| v as f32).collect())
}

/// A whole number in `0..=max`, refusing NaN, fractions and negatives (which the glue would
/// otherwise turn into 0 or a huge unsigned value).
fn whole_number(value: f64, name: &str, max: usize) -> Result<usize, JsError> {
    if value.fract() == 0.0 && (0.0..=max as f64).contains(&value) {
        Ok(value as usize)
    } else {
        Err(JsError::new(&format!("{name} must be a whole number from 0 to {max}, not {value}")))
    }
}

/// An optional feature (a description's, a frame's): `null` or `undefined` for none.
fn optional_feature(value: &JsValue, name: &str) -> Result<Option<Vec<f32>>, JsError> {
    (!value.is_null_or_undefined()).then(|| floats_of(value, name)).transpose()
}

/// A string argument, refusing anything else before the glue sees it.
fn text_of(value: &JsValue, name: &str) -> Result<String, JsError> {
    value.as_string().ok_or_else(|| JsError::new(&format!("{name} must be a string such as \"LW\"")))
}

/// The first number in `value` (an options object, nested a few levels at most) that is NaN or
/// infinite, named by its path.
fn non_finite_number(value: &JsValue, path: &str, depth: usize) -> Option<String> {
    if let Some(number) = value.as_f64() {
        let written = match number {
            n if n.is_nan() => "NaN",
            f64::INFINITY => "Infinity",
            f64::NEG_INFINITY => "-Infinity",
            _ => return None,
        };
        return Some(format!("{path} is {written}, not a finite number"));
    }
    if depth > 3 || !value.is_object() {
        return None;
    }
    js_sys::Object::entries(value.unchecked_ref()).iter().find_map(|entry| {
        let pair: Array = entry.unchecked_into();
        let key = pair.get(0).as_string().unwrap_or_default();
        non_finite_number(&pair.get(1), &format!("{path}.{key}"), depth + 1)
    })
}

/// The VQ-VAE decoder: part codes to a window of SMPL-22 joints.
#[wasm_bindgen]
pub struct MotionDecoder {
    bundle: VqVaeBundle,
}

#[wasm_bindgen]
impl MotionDecoder {
    /// Loads weights (the bytes of `weights/vqvae-part_aware-cpu.bin`).
    #[wasm_bindgen(constructor)]
    pub fn new(#[wasm_bindgen(unchecked_param_type = "Uint8Array")] weights: JsValue) -> Result<MotionDecoder, JsError> {
        Ok(Self { bundle: VqVaeBundle::from_bytes(&bytes_of(&weights, "weights")?).map_err(js_error)? })
    }

    /// Number of codebooks (6 body parts, or 1 for the holistic variant).
    #[wasm_bindgen(getter)]
    pub fn codebooks(&self) -> usize {
        self.bundle.model.codebooks.len()
    }

    /// Codes in each codebook.
    #[wasm_bindgen(getter, js_name = codebookSize)]
    pub fn codebook_size(&self) -> usize {
        self.bundle.model.codebooks.first().map_or(0, |b| b.size())
    }

    /// Motion frames per token.
    #[wasm_bindgen(getter, js_name = framesPerToken)]
    pub fn frames_per_token(&self) -> usize {
        self.bundle.config.downsampling()
    }

    /// Decodes `codes` (codebook-major: `codes[book * tokens + token]`) to joint positions,
    /// `frames x 22 x 3` in metres, Y up, with frames = tokens x framesPerToken.
    pub fn decode(
        &self,
        #[wasm_bindgen(unchecked_param_type = "Uint32Array | number[]")] codes: JsValue,
        tokens: f64,
    ) -> Result<Float32Array, JsError> {
        let codes: Vec<u32> = numbers_of(&codes, "codes")?
            .into_iter()
            .map(|code| if code.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&code) { Ok(code as u32) } else { Err(JsError::new(&format!("code {code} is not a whole number"))) })
            .collect::<Result<_, _>>()?;
        let tokens = whole_number(tokens, "tokens", crate::prior::MAX_DECODE_TOKENS)?;
        let joints = self.bundle.decode_joints(&codes, tokens).map_err(js_error)?;
        Ok(Float32Array::from(joints.to_flat().as_slice()))
    }
}

/// Capture from 1 to 3 worn sensors: the sensor encoder, the VQ-VAE decoder and, on request,
/// test-time optimisation.
#[wasm_bindgen]
pub struct MotionCapture {
    pipeline: Rc<Pipeline>,
    /// Fingerprint of the VQ-VAE file the capture decodes through: a feedback encoder must use
    /// the same one.
    prior: u64,
    /// The feedback loop's encoder, shared with the sessions already started.
    feedback: SharedFeedback,
}

/// The encoder that reads generated descriptions, once a page loads it.
type SharedFeedback = Rc<RefCell<Option<Rc<Pipeline>>>>;

/// One captured window.
#[wasm_bindgen]
pub struct CapturedWindow {
    window: crate::capture::CapturedWindow,
}

/// A stop reason as JS sees it: `"off"` when optimisation was not asked for.
fn stop_name(stop: Option<Stop>) -> String {
    stop.map_or("off", Stop::name).into()
}

#[wasm_bindgen]
impl CapturedWindow {
    /// Joint positions, `frames x 22 x 3`, metres, Y up, in the window's frame.
    #[wasm_bindgen(getter)]
    pub fn joints(&self) -> Float32Array {
        Float32Array::from(self.window.joints().to_flat().as_slice())
    }

    /// Part codes, `codes[part * tokens + token]`.
    #[wasm_bindgen(getter)]
    pub fn codes(&self) -> Uint32Array {
        Uint32Array::from(self.window.capture.codes.as_slice())
    }

    /// Milliseconds spent in the encoder and decoder.
    #[wasm_bindgen(getter, js_name = encodeMs)]
    pub fn encode_ms(&self) -> f64 {
        self.window.encode_ms
    }

    /// Milliseconds spent optimising (0 when not asked).
    #[wasm_bindgen(getter, js_name = optimiseMs)]
    pub fn optimise_ms(&self) -> f64 {
        self.window.optimise_ms()
    }

    /// Why optimisation ended (`"off"` when not asked).
    #[wasm_bindgen(getter)]
    pub fn stop(&self) -> String {
        stop_name(self.window.stop())
    }
}

#[wasm_bindgen]
impl MotionCapture {
    /// With no arguments, the shipped model embedded in the package (f16 copies of
    /// `weights/encoder-cpu.bin` and `weights/vqvae-part_aware-cpu.bin`); or the bytes of a sensor
    /// encoder's weight file and of the VQ-VAE it was trained against, for a page that hosts or
    /// caches its own.
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array | null")] encoder: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array | null")] prior: JsValue,
    ) -> Result<MotionCapture, JsError> {
        let (encoder, prior): (Cow<[u8]>, Cow<[u8]>) = match (optional_bytes(&encoder, "encoder")?, optional_bytes(&prior, "prior")?) {
            (Some(encoder), Some(prior)) => (encoder.into(), prior.into()),
            (None, None) => {
                let (encoder, prior) = embedded_weights().map_err(js_error)?;
                (encoder.into(), prior.into())
            }
            _ => return Err(JsError::new("give both the encoder and the VQ-VAE weight bytes, or neither for the embedded model")),
        };
        let model = CaptureModel::from_bytes(&encoder, &prior).map_err(js_error)?;
        Ok(Self { pipeline: Rc::new(Pipeline::new(model)), prior: fnv1a64(&prior), feedback: SharedFeedback::default() })
    }

    /// The feedback loop's encoder: the bytes of an encoder fine-tuned on generated descriptions
    /// (the PWA serves `addons/encoder-cpu-generated-tuned.f16.bin`), which then reads every
    /// description fed back with `LiveSession.feedBack`, in this capture's sessions started
    /// before or after.
    /// `prior`: the VQ-VAE bytes this capture was made with, or `null` for the embedded one.
    #[wasm_bindgen(js_name = loadFeedbackEncoder)]
    pub fn load_feedback_encoder(
        &self,
        #[wasm_bindgen(unchecked_param_type = "Uint8Array")] encoder: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "Uint8Array | null")] prior: JsValue,
    ) -> Result<(), JsError> {
        let encoder = bytes_of(&encoder, "encoder")?;
        let prior: Cow<[u8]> = match optional_bytes(&prior, "prior")? {
            Some(prior) => prior.into(),
            None => embedded_weights().map_err(js_error)?.1.into(),
        };
        if fnv1a64(&prior) != self.prior {
            return Err(JsError::new("the feedback encoder must decode through this capture's VQ-VAE: give the VQ-VAE bytes the capture was made with"));
        }
        let model = CaptureModel::from_bytes(&encoder, &prior).map_err(js_error)?;
        if model.config.text_width != self.pipeline.model.config.text_width {
            return Err(JsError::new(&format!(
                "the feedback encoder reads descriptions of {:?} numbers and this capture's reads {:?}: it must read what the capture reads",
                model.config.text_width, self.pipeline.model.config.text_width
            )));
        }
        *self.feedback.borrow_mut() = Some(Rc::new(Pipeline::new(model)));
        Ok(())
    }

    /// Whether `loadFeedbackEncoder` has given this capture the feedback loop's encoder.
    #[wasm_bindgen(getter, js_name = hasFeedbackEncoder)]
    pub fn has_feedback_encoder(&self) -> bool {
        self.feedback.borrow().is_some()
    }

    /// The length of the description feature the encoder reads (384, all-MiniLM-L6-v2's), or
    /// `undefined` for an encoder that reads no text.
    #[wasm_bindgen(getter, js_name = textWidth)]
    pub fn text_width(&self) -> Option<usize> {
        self.pipeline.model.config.text_width
    }

    /// The length of the image feature the encoder reads (5120, `ImageEncoder.featureWidth`), or
    /// `undefined` for an encoder that reads no images.
    #[wasm_bindgen(getter, js_name = imageWidth)]
    pub fn image_width(&self) -> Option<usize> {
        self.pipeline.model.config.image_width
    }

    /// A streaming session over live samples (see `SessionOptions` in the type definitions).
    #[wasm_bindgen(js_name = startSession)]
    pub fn start_session(&self, options: SessionOptionsJs) -> Result<LiveSession, JsError> {
        let options: JsValue = options.into();
        // JSON would turn NaN and Infinity into null, which reads as "use the default".
        if let Some(problem) = non_finite_number(&options, "options", 0) {
            return Err(JsError::new(&format!("session options: {problem}")));
        }
        // Through JSON so misspelt option names are refused rather than ignored.
        let text = js_sys::JSON::stringify(&options)
            .ok()
            .and_then(|text| text.as_string())
            .ok_or_else(|| JsError::new("session options: give a plain object such as { slots: \"LP+LW\" }"))?;
        let config = SessionConfig::from_json(&text).map_err(js_error)?;
        Ok(LiveSession { session: config.start().map_err(js_error)?, pipeline: self.pipeline.clone(), feedback: self.feedback.clone() })
    }

    /// Captures one 64-frame window at 20 fps. `slots` names the worn slots (`"LW+RP"`; LW, RW,
    /// LP, RP, H); per frame and slot, `acceleration` holds `[x, y, z]` m/s^2 without gravity and
    /// `orientation` a unit quaternion `[x, y, z, w]`, both in the window's world frame (Y up).
    /// `iterations` of test-time optimisation; 0 turns it off. `description`, optional: the
    /// sentence feature of what the person is doing (see `LiveSession.describe`). `image`,
    /// optional: the feature of a camera frame taken during the window (`ImageEncoder.features`).
    #[wasm_bindgen(js_name = captureWindow)]
    pub fn capture_window(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] slots: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] acceleration: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] orientation: JsValue,
        iterations: f64,
        #[wasm_bindgen(unchecked_optional_param_type = "Float32Array | number[] | null")] description: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "Float32Array | number[] | null")] image: JsValue,
    ) -> Result<CapturedWindow, JsError> {
        let slots = text_of(&slots, "slots")?;
        let (acceleration, orientation) = (floats_of(&acceleration, "acceleration")?, floats_of(&orientation, "orientation")?);
        let iterations = whole_number(iterations, "iterations", MAX_ITERATIONS)?;
        let (description, image) = (optional_feature(&description, "description")?, optional_feature(&image, "image")?);
        let window = ImuWindow::from_flat(MOTION_FPS, &slots, &acceleration, &orientation).map_err(js_error)?;
        let options = (iterations > 0).then(|| OptimiseOptions { iterations, ..OptimiseOptions::default() });
        let context = WindowContext { text: description.as_deref(), image: image.as_deref() };
        let window = self.pipeline.capture_window_in_context(&window, context, options.as_ref()).map_err(js_error)?;
        Ok(CapturedWindow { window })
    }
}

/// The encoder's and the VQ-VAE's weight files embedded in the package.
#[cfg(feature = "embedded-weights")]
fn embedded_weights() -> crate::Result<(&'static [u8], &'static [u8])> {
    static ENCODER: &[u8] = include_bytes!("../weights/encoder-cpu.f16.bin");
    static PRIOR: &[u8] = include_bytes!("../weights/vqvae-part_aware-cpu.f16.bin");
    Ok((ENCODER, PRIOR))
}

#[cfg(not(feature = "embedded-weights"))]
fn embedded_weights() -> crate::Result<(&'static [u8], &'static [u8])> {
    Err(crate::Error::Model("this build embeds no weights (feature `embedded-weights`): pass the encoder and VQ-VAE weight bytes".into()))
}

/// The sentence feature of a description without the server: MiniLM's own word pieces and a
/// table of their vectors distilled from MiniLM (`train text-table`; its agreement with MiniLM is
/// in `reports/static-text.md`), for `captureWindow` and `LiveSession.describe` offline.
#[wasm_bindgen]
pub struct TextEmbedder {
    table: StaticTextEncoder,
}

#[wasm_bindgen]
impl TextEmbedder {
    /// With no argument, the table embedded in the package (`weights/text-static.bin`); or a
    /// table file's bytes.
    #[wasm_bindgen(constructor)]
    pub fn new(#[wasm_bindgen(unchecked_optional_param_type = "Uint8Array | null")] table: JsValue) -> Result<TextEmbedder, JsError> {
        let table = match table.is_null_or_undefined() {
            true => embedded_text_table(),
            false => StaticTextEncoder::from_bytes(&bytes_of(&table, "table")?),
        }
        .map_err(js_error)?;
        Ok(Self { table })
    }

    /// The unit-length feature of `text` (384 numbers); an error for a text that is empty, over
    /// 4096 bytes, or made of no word the table knows.
    pub fn embed(&self, #[wasm_bindgen(unchecked_param_type = "string")] text: JsValue) -> Result<Float32Array, JsError> {
        let text = text.as_string().ok_or_else(|| JsError::new("text must be a string"))?;
        let feature = self.table.feature(&text).map_err(js_error)?;
        Ok(Float32Array::from(feature.feature.as_slice()))
    }

    /// The share of `text`'s word pieces the table has a vector for (0 to 1).
    #[wasm_bindgen(js_name = knownShare)]
    pub fn known_share(&self, #[wasm_bindgen(unchecked_param_type = "string")] text: JsValue) -> Result<f64, JsError> {
        let text = text.as_string().ok_or_else(|| JsError::new("text must be a string"))?;
        let feature = self.table.feature(&text).map_err(js_error)?;
        Ok(feature.known as f64 / feature.pieces as f64)
    }
}

#[cfg(feature = "embedded-weights")]
fn embedded_text_table() -> crate::Result<StaticTextEncoder> {
    static TABLE: &[u8] = include_bytes!("../weights/text-static.bin");
    StaticTextEncoder::from_bytes(TABLE)
}

#[cfg(not(feature = "embedded-weights"))]
fn embedded_text_table() -> crate::Result<StaticTextEncoder> {
    Err(crate::Error::Model("this build embeds no text table (feature `embedded-weights`): pass a table file's bytes".into()))
}

/// The image add-on: a camera frame's feature for the capture's image token (EfficientNet-Lite0,
/// frozen). Its weights are not in the package: a page fetches the add-on file
/// (`image-efficientnet-lite0.bin`, 6.9 MB) when it first needs it and hands its bytes over.
#[wasm_bindgen(js_name = ImageEncoder)]
pub struct WebImageEncoder {
    encoder: ImageEncoder,
}

/// The most bytes a frame may hold: four times a square frame 512 pixels wide, well above the
/// 224 x 224 the encoder reads, so a wrong size is named without copying a huge array.
const MAX_FRAME_BYTES: u32 = 4 * 512 * 512;

/// A frame's RGBA or RGB bytes when `value` is a byte array (a `Uint8ClampedArray`, as
/// `ImageData.data`, or a `Uint8Array`), `None` when it is something else; an error past
/// [`MAX_FRAME_BYTES`], before anything is copied.
fn frame_bytes(value: &JsValue) -> Result<Option<Vec<u8>>, JsError> {
    let too_long = |length: u32| JsError::new(&format!("the frame holds {length} bytes, more than {MAX_FRAME_BYTES}: draw it into a 224x224 canvas first"));
    if let Some(clamped) = value.dyn_ref::<js_sys::Uint8ClampedArray>() {
        return if clamped.length() > MAX_FRAME_BYTES { Err(too_long(clamped.length())) } else { Ok(Some(clamped.to_vec())) };
    }
    if let Some(plain) = value.dyn_ref::<js_sys::Uint8Array>() {
        return if plain.length() > MAX_FRAME_BYTES { Err(too_long(plain.length())) } else { Ok(Some(plain.to_vec())) };
    }
    Ok(None)
}

#[wasm_bindgen(js_class = ImageEncoder)]
impl WebImageEncoder {
    /// Loads the add-on file's bytes; refuses another file or one cut short.
    #[wasm_bindgen(constructor)]
    pub fn new(#[wasm_bindgen(unchecked_param_type = "Uint8Array")] add_on: JsValue) -> Result<WebImageEncoder, JsError> {
        Ok(Self { encoder: ImageEncoder::from_bytes(&bytes_of(&add_on, "add-on")?).map_err(js_error)? })
    }

    /// The width and height of the frames it reads (224).
    #[wasm_bindgen(getter, js_name = frameSize)]
    pub fn frame_size(&self) -> usize {
        self.encoder.config().image_size
    }

    /// The length of a frame's feature (5120: 1280 channels averaged over each quarter of the view).
    #[wasm_bindgen(getter, js_name = featureWidth)]
    pub fn feature_width(&self) -> usize {
        self.encoder.feature_width()
    }

    /// The feature of one `frameSize` x `frameSize` frame: an `ImageData` (or any `{ data, width,
    /// height }`), or the frame's bytes alone, RGBA or RGB row by row.
    pub fn features(&self, #[wasm_bindgen(unchecked_param_type = "ImageData | Uint8ClampedArray | Uint8Array")] frame: JsValue) -> Result<Float32Array, JsError> {
        let size = self.frame_size();
        let not_a_frame = || JsError::new("a frame must be an ImageData, or its RGBA (or RGB) bytes as a Uint8ClampedArray or Uint8Array");
        let (bytes, width, height) = match frame_bytes(&frame)? {
            Some(bytes) => (bytes, size, size),
            // An ImageData-like object (reading a field of anything else gives undefined).
            None => {
                let field = |name: &str| js_sys::Reflect::get(&frame, &JsValue::from_str(name)).unwrap_or(JsValue::UNDEFINED);
                let side = |name: &str| whole_number(field(name).as_f64().unwrap_or(f64::NAN), &format!("the frame's {name}"), 1 << 14);
                (frame_bytes(&field("data"))?.ok_or_else(not_a_frame)?, side("width")?, side("height")?)
            }
        };
        let layout = if bytes.len() == width * height * 3 { PixelLayout::Rgb } else { PixelLayout::Rgba };
        let feature = self.encoder.features(Frame { bytes: &bytes, width, height, layout }).map_err(js_error)?;
        Ok(Float32Array::from(feature.as_slice()))
    }
}

/// The 22 SMPL joint names in output order.
#[wasm_bindgen(js_name = jointNames)]
pub fn joint_names() -> Array {
    JOINT_NAMES.iter().map(|n| JsValue::from_str(n)).collect()
}

#[wasm_bindgen(typescript_custom_section)]
const SESSION_TYPES: &'static str = r#"
/** How one device's samples arrive. Defaults follow DeviceMotionEvent and DeviceOrientationEvent. */
export interface StreamFormat {
  /** "m/s2" (default) or "g". */
  accelerationUnit?: "m/s2" | "g";
  /** "device" (default: the device's own axes) or "earth" (X east, Y north, Z up). */
  accelerationFrame?: "device" | "earth";
  /** True for accelerationIncludingGravity and raw accelerometers (default false). */
  includesGravity?: boolean;
  /** Device-to-earth rotation: DeviceOrientation [alpha, beta, gamma] degrees (default),
   *  a quaternion [x, y, z, w] or [w, x, y, z], or a row-major 3x3 matrix. */
  orientation?: "euler-degrees" | "quaternion-xyzw" | "quaternion-wxyz" | "matrix";
}

/** Options of MotionCapture.startSession. */
export interface SessionOptions {
  /** Worn slots joined by "+": LW, RW (wrists), LP, RP (hip pockets), H (head); 1 to 3. */
  slots: string;
  /** The format of every device... */
  format?: StreamFormat;
  /** ...unless overridden per slot, e.g. { LW: { accelerationUnit: "g" } }. */
  formats?: { [slot: string]: StreamFormat };
  /** Frames (20 fps) between window starts; default 16 (0.8 s). */
  hopFrames?: number;
  /** Frames held back so newer windows can refine them; default 16. */
  lagFrames?: number;
  /** Longest hole between two samples that is interpolated, ms; default 250. */
  maxGapMs?: number;
  /** Test-time optimisation of every window; leave out for capture alone. */
  optimise?: { iterations?: number; timeBudgetMs?: number } | null;
  /** How each device is worn, which gives its heading at calibration (each orientation filter
   *  without a magnetometer has its own): e.g. { RP: "top-down-screen-in" }. Default: "watch" on
   *  LW and RW, "top-up-screen-out" (a front pocket, top up, screen facing out) on LP, RP and H. */
  mounting?: { [slot: string]: Mounting };
}

/** A device's placement: a phone top up or down, its screen facing out of the body or towards it;
 *  a watch on the back of the wrist, worn the usual way; or any device by its axis pointing down
 *  the limb (towards the knee or the hand) and its axis pointing out of the body, at right angles. */
export type Mounting = "top-up-screen-out" | "top-up-screen-in" | "top-down-screen-out" | "top-down-screen-in" | "watch"
  | { axes: { down: DeviceAxis; out: DeviceAxis } };

/** One of a device's axes, signed (x to the screen's right, y to its top, z out of the screen). */
export type DeviceAxis = "+x" | "-x" | "+y" | "-y" | "+z" | "-z";

/** What LiveSession.status() returns. */
export interface SessionStatus {
  slots: string;
  samples: number[];
  rateHz: number[];
  lastSampleMs: (number | null)[];
  framesResampled: number;
  framesGivenOut: number;
  windows: number;
  gaps: number;
  calibrated: boolean;
}
"#;

#[wasm_bindgen]
extern "C" {
    #[wasm_bindgen(typescript_type = "SessionOptions")]
    pub type SessionOptionsJs;
    #[wasm_bindgen(typescript_type = "SessionStatus")]
    pub type SessionStatusJs;
}

/// Live capture: push timestamped samples as they arrive, call `step()` to get the frames that
/// are final. Frames are 20 fps from the first moment every worn device has a sample (or from the
/// end of the last calibration).
#[wasm_bindgen]
pub struct LiveSession {
    session: CaptureSession,
    pipeline: Rc<Pipeline>,
    feedback: SharedFeedback,
}

/// Frames given out by `step()` or `finish()`.
#[wasm_bindgen]
pub struct SessionFrames {
    output: SessionOutput,
}

#[wasm_bindgen]
impl SessionFrames {
    /// Index of the first frame (its time is the session start + firstFrame / 20 s).
    #[wasm_bindgen(getter, js_name = firstFrame)]
    pub fn first_frame(&self) -> usize {
        self.output.first_frame
    }

    #[wasm_bindgen(getter)]
    pub fn frames(&self) -> usize {
        self.output.frames()
    }

    /// Joint positions, `frames x 22 x 3`, metres, Y up, the body facing +Z at calibration.
    #[wasm_bindgen(getter)]
    pub fn joints(&self) -> Float32Array {
        let flat: Vec<f32> = self.output.joints.iter().flat_map(|p| p.to_array()).collect();
        Float32Array::from(flat.as_slice())
    }

    /// The pelvis path, `frames x 3`.
    #[wasm_bindgen(getter)]
    pub fn root(&self) -> Float32Array {
        let flat: Vec<f32> = self.output.joints.chunks(JOINT_COUNT).flat_map(|frame| frame[0].to_array()).collect();
        Float32Array::from(flat.as_slice())
    }

    /// Part codes of the newest window captured (empty when none was).
    #[wasm_bindgen(getter)]
    pub fn codes(&self) -> Uint32Array {
        Uint32Array::from(self.output.codes.as_slice())
    }

    /// Windows captured in this call.
    #[wasm_bindgen(getter)]
    pub fn windows(&self) -> usize {
        self.output.windows
    }

    #[wasm_bindgen(getter, js_name = encodeMs)]
    pub fn encode_ms(&self) -> f64 {
        self.output.encode_ms
    }

    #[wasm_bindgen(getter, js_name = optimiseMs)]
    pub fn optimise_ms(&self) -> f64 {
        self.output.optimise_ms
    }

    /// Why the newest optimisation stopped: "off" without optimisation, "" with no window.
    #[wasm_bindgen(getter)]
    pub fn stop(&self) -> String {
        match self.output.windows {
            0 => String::new(),
            _ => stop_name(self.output.stop),
        }
    }
}

#[wasm_bindgen]
impl LiveSession {
    /// One sample of a worn `slot` at `timestampMs` (any clock in ms, increasing per slot), in that
    /// slot's format: `acceleration` 3 values, `orientation` 3, 4 or 9 by format.
    pub fn push(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string")] slot: JsValue,
        timestamp_ms: f64,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] acceleration: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] orientation: JsValue,
    ) -> Result<(), JsError> {
        let slot = Slot::from_code(&text_of(&slot, "slot")?).map_err(js_error)?;
        let (acceleration, orientation) = (floats_of(&acceleration, "acceleration")?, floats_of(&orientation, "orientation")?);
        self.session.push(slot, timestamp_ms, &acceleration, &orientation).map_err(js_error)
    }

    /// What the person is doing, for the windows captured from now on: a description's
    /// sentence feature (a Float32Array of the encoder's text width, 384: what the server's
    /// `/api/embed-text` and `/api/describe` answer as `feature`), or `null` for the IMUs alone.
    /// Needs an encoder that reads text.
    pub fn describe(&mut self, #[wasm_bindgen(unchecked_param_type = "Float32Array | number[] | null")] feature: JsValue) -> Result<(), JsError> {
        self.read_description(&feature, DescriptionSource::Given)
    }

    /// As `describe`, for a description the server generated from this session's own codes
    /// (`/api/describe`'s `feature`), the paper's feedback loop: the encoder of
    /// `MotionCapture.loadFeedbackEncoder` reads it when one is loaded (an encoder not fine-tuned
    /// on generated descriptions captures slightly worse with them than without).
    #[wasm_bindgen(js_name = feedBack)]
    pub fn feed_back(&mut self, #[wasm_bindgen(unchecked_param_type = "Float32Array | number[] | null")] feature: JsValue) -> Result<(), JsError> {
        self.read_description(&feature, DescriptionSource::Generated)
    }

    fn read_description(&mut self, feature: &JsValue, source: DescriptionSource) -> Result<(), JsError> {
        let feature = optional_feature(feature, "description")?;
        self.with_models(|session, models| session.describe(feature, source, models))
    }

    /// Runs `call` on the session with the capture's models (the feedback encoder as loaded now).
    fn with_models<T>(&mut self, call: impl FnOnce(&mut CaptureSession, SessionModels) -> crate::Result<T>) -> Result<T, JsError> {
        let feedback = self.feedback.borrow().clone();
        call(&mut self.session, SessionModels { capture: &self.pipeline, feedback: feedback.as_deref() }).map_err(js_error)
    }

    /// What the camera sees, for the windows captured from now on: a frame's image feature
    /// (`ImageEncoder.features`, 5120 numbers), or `null` for none. Needs an encoder that reads
    /// images; a page takes one frame per window (every `hopFrames` / 20 s).
    pub fn see(&mut self, #[wasm_bindgen(unchecked_param_type = "Float32Array | number[] | null")] feature: JsValue) -> Result<(), JsError> {
        let feature = optional_feature(&feature, "image")?;
        self.session.see(feature, &self.pipeline).map_err(js_error)
    }

    /// Captures every complete window and returns the frames that are final.
    pub fn step(&mut self) -> Result<SessionFrames, JsError> {
        let output = self.with_models(|session, models| session.step(models))?;
        Ok(SessionFrames { output })
    }

    /// The end of a recording: every frame still held.
    pub fn finish(&mut self) -> Result<SessionFrames, JsError> {
        let output = self.with_models(|session, models| session.finish(models))?;
        Ok(SessionFrames { output })
    }

    /// Heading reset: the wearer stood still, arms hanging, facing forward for the last `seconds`;
    /// `facingDegrees` is the compass heading they faced when every device reports against
    /// north (else each device's heading comes from its mounting, `SessionOptions.mounting`).
    #[wasm_bindgen(js_name = calibrateStanding)]
    pub fn calibrate_standing(&mut self, seconds: f64, facing_degrees: Option<f32>) -> Result<(), JsError> {
        self.session.calibrate(Pose::Standing, seconds, facing_degrees).map_err(js_error)
    }

    /// As `calibrateStanding`, with the arms held out in a T-pose.
    #[wasm_bindgen(js_name = calibrateTPose)]
    pub fn calibrate_t_pose(&mut self, seconds: f64, facing_degrees: Option<f32>) -> Result<(), JsError> {
        self.session.calibrate(Pose::TPose, seconds, facing_degrees).map_err(js_error)
    }

    /// As `calibrateStanding`, seated upright on a chair with the hands on the thighs (taken to slope
    /// down to the knees, 76 degrees from hanging, as people sit).
    #[wasm_bindgen(js_name = calibrateSeated)]
    pub fn calibrate_seated(&mut self, seconds: f64, facing_degrees: Option<f32>) -> Result<(), JsError> {
        self.session.calibrate(Pose::Seated, seconds, facing_degrees).map_err(js_error)
    }

    /// The calibration in use, for `restoreCalibration` of another session of the same devices;
    /// `undefined` before any.
    pub fn calibration(&self) -> Option<Calibration> {
        self.session.calibration().map(|calibration| Calibration { calibration })
    }

    /// Calibrates with another session's calibration (of the same slots, fed the same orientation
    /// filters' output), starting the motion afresh at the newest sample, or at the first to come.
    /// A recording that holds still only at its end: replay it up to there through one session,
    /// calibrate it, and replay it from its start through a second session restored with this.
    #[wasm_bindgen(js_name = restoreCalibration)]
    pub fn restore_calibration(&mut self, calibration: &Calibration) -> Result<(), JsError> {
        self.session.restore_calibration(&calibration.calibration).map_err(js_error)
    }

    /// Sample counts, rates, gaps and windows so far.
    pub fn status(&self) -> Result<SessionStatusJs, JsError> {
        let serializer = serde_wasm_bindgen::Serializer::json_compatible();
        let value = serde::Serialize::serialize(&self.session.status(), &serializer).map_err(|e| JsError::new(&e.to_string()))?;
        Ok(value.into())
    }
}

/// What a session's calibration found (`LiveSession.calibration()`).
#[wasm_bindgen]
pub struct Calibration {
    calibration: SessionCalibration,
}

#[wasm_bindgen]
impl Calibration {
    /// The pose calibrated in: `"standing"`, `"seated"` or `"tpose"`, as the page names them.
    #[wasm_bindgen(getter)]
    pub fn pose(&self) -> String {
        match self.calibration.pose() {
            Pose::Standing => "standing",
            Pose::Seated => "seated",
            Pose::TPose => "tpose",
        }
        .to_string()
    }
}

/// Orientation for a device that gives only accelerometer and gyroscope (a complementary
/// filter; the heading is relative to the first sample). Feed its quaternions to a session with
/// `orientation: "quaternion-xyzw"`.
#[wasm_bindgen(js_name = OrientationFilter)]
pub struct WebOrientationFilter {
    filter: crate::sensors::orientation_filter::OrientationFilter,
}

#[wasm_bindgen(js_class = OrientationFilter)]
impl WebOrientationFilter {
    #[wasm_bindgen(constructor)]
    pub fn new() -> WebOrientationFilter {
        Self { filter: Default::default() }
    }

    /// `acceleration` with gravity (m/s^2) and `rotationRate` (rad/s), both `[x, y, z]` in the
    /// device frame; returns the device-to-earth quaternion `[x, y, z, w]`.
    pub fn update(
        &mut self,
        timestamp_ms: f64,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] acceleration: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]", js_name = rotationRate)] rotation_rate: JsValue,
    ) -> Result<Float32Array, JsError> {
        let (acceleration, rotation_rate) = (floats_of(&acceleration, "acceleration")?, floats_of(&rotation_rate, "rotationRate")?);
        if acceleration.len() != 3 || rotation_rate.len() != 3 {
            return Err(JsError::new("acceleration and rotationRate each take 3 values"));
        }
        let rotation = self
            .filter
            .update(timestamp_ms, glam::Vec3::from_slice(&acceleration), glam::Vec3::from_slice(&rotation_rate))
            .map_err(js_error)?;
        Ok(Float32Array::from(rotation.to_array().as_slice()))
    }
}

impl Default for WebOrientationFilter {
    fn default() -> Self {
        Self::new()
    }
}
