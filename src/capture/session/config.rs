//! What a session is asked to do: the options in Rust, and the options object a page passes.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::CaptureSession;
use crate::optimise::OptimiseOptions;
use crate::optimise::refine::MAX_ITERATIONS;
use crate::sensors::mounting::Mounting;
use crate::sensors::stream::StreamFormat;
use crate::sensors::{PerSlot, Slot};
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SessionOptions {
    /// Frames between window starts (16 = a window every 0.8 s).
    pub hop_frames: usize,
    /// Frames held back for newer windows to refine before a frame is given out.
    pub lag_frames: usize,
    /// Longest hole between two samples of a device that is interpolated, milliseconds.
    pub max_gap_ms: f64,
    /// Test-time optimisation of every window; `None` is capture alone.
    pub optimise: Option<OptimiseOptions>,
    /// How each device is worn, which gives its heading at calibration.
    pub mounting: PerSlot<Mounting>,
}

impl Default for SessionOptions {
    fn default() -> Self {
        Self { hop_frames: 16, lag_frames: 16, max_gap_ms: 250.0, optimise: None, mounting: PerSlot::from_fn(Mounting::usual) }
    }
}

/// A session as a page describes it (the JS options object): the worn slots, one format for
/// every device with per-slot overrides, the window timing and optimisation.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SessionConfig {
    /// Worn slots, such as `"LP+LW"`.
    pub slots: String,
    #[serde(default)]
    pub format: StreamFormat,
    /// Per-slot formats by slot code (`{"LW": {...}}`), overriding `format`.
    #[serde(default)]
    pub formats: BTreeMap<String, StreamFormat>,
    pub hop_frames: Option<usize>,
    pub lag_frames: Option<usize>,
    pub max_gap_ms: Option<f64>,
    /// Test-time optimisation of every window; absent or `null` turns it off.
    pub optimise: Option<OptimiseConfig>,
    /// How devices are worn, by slot code (`{"RP": "top-down-screen-in"}`); unnamed slots take
    /// [`Mounting::usual`].
    #[serde(default)]
    pub mounting: BTreeMap<String, Mounting>,
}

/// The optimisation a page asks for; unset fields take the library's defaults.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct OptimiseConfig {
    pub iterations: Option<usize>,
    pub time_budget_ms: Option<f64>,
}

impl SessionConfig {
    /// The options from JSON, refusing unknown names (a misspelt option would otherwise be
    /// silently ignored).
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Stream(format!("session options: {e}")))
    }

    pub fn start(&self) -> Result<CaptureSession> {
        let mut formats = PerSlot::filled(self.format);
        for (code, format) in &self.formats {
            formats[Slot::from_code(code)?] = *format;
        }
        let defaults = SessionOptions::default();
        let mut mounting = defaults.mounting;
        for (code, worn) in &self.mounting {
            mounting[Slot::from_code(code)?] = *worn;
        }
        if let Some(iterations) = self.optimise.and_then(|asked| asked.iterations)
            && iterations > MAX_ITERATIONS
        {
            return Err(Error::Stream(format!("optimise.iterations {iterations} is more than {MAX_ITERATIONS}")));
        }
        if let Some(budget) = self.optimise.and_then(|asked| asked.time_budget_ms)
            && !(budget > 0.0 && budget.is_finite())
        {
            return Err(Error::Stream(format!("optimise.timeBudgetMs {budget} must be a positive number")));
        }
        let optimise = self.optimise.map(|asked| {
            let library = OptimiseOptions::default();
            OptimiseOptions {
                iterations: asked.iterations.unwrap_or(library.iterations),
                time_budget_ms: asked.time_budget_ms.or(library.time_budget_ms),
                ..library
            }
        });
        let options = SessionOptions {
            hop_frames: self.hop_frames.unwrap_or(defaults.hop_frames),
            lag_frames: self.lag_frames.unwrap_or(defaults.lag_frames),
            max_gap_ms: self.max_gap_ms.unwrap_or(defaults.max_gap_ms),
            optimise,
            mounting,
        };
        CaptureSession::new(&self.slots, formats, options)
    }
}
