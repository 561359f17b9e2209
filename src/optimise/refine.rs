//! Test-time optimisation: the decoder's input latent (the concatenated part features), started
//! at the encoder's latent, is the only parameter; the frozen decoder and the
//! differentiable recovery give joints, and L-BFGS with a strong Wolfe line search lowers the
//! sensor energy within an iteration and an optional time budget.

use std::cell::Cell;

use burn::module::{Module, Param};
use burn::optim::{GradientsParams, LBFGSConfig, LineSearchFn};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use super::energy::{EnergyWeights, SensorTargets, sensor_terms};
use super::kinematics::joints_from_features;
use crate::clock::now_ms;
use crate::capture::model::Capture;
use crate::prior::{VqVae, VqVaeBundle};
use crate::motion::JointSequence;
use crate::motion::representation::{FEATURE_DIM, Features, recover_joints};
use crate::motion::window::MOTION_FPS;
use crate::sensors::ImuWindow;
use crate::sensors::calibration::Calibration;
use crate::{Error, Result};

/// The most L-BFGS iterations one window may be given: the paper's 1,000.
pub const MAX_ITERATIONS: usize = 1000;

/// Iterations per L-BFGS call when a time budget is set: the clock is read between calls.
const ITERATIONS_PER_CALL: usize = 5;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimiseOptions {
    /// L-BFGS iterations at most (the paper runs up to 1000 on a GPU).
    pub iterations: usize,
    /// Curvature pairs L-BFGS keeps.
    pub history: usize,
    /// Stop when an iteration changes the energy or the latent by less than this.
    pub tolerance: f64,
    /// Stop after this many milliseconds (checked every few iterations).
    pub time_budget_ms: Option<f64>,
    pub weights: EnergyWeights,
}

impl Default for OptimiseOptions {
    fn default() -> Self {
        Self { iterations: 20, history: 10, tolerance: 1e-6, time_budget_ms: None, weights: EnergyWeights::default() }
    }
}

/// Why the optimisation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The energy stopped changing.
    Converged,
    IterationBudget,
    TimeBudget,
    /// The energy did not fall below the encoder's; its result is kept.
    NoImprovement,
    /// The energy or the latent became NaN or infinite; the encoder's result is kept.
    NonFinite,
}

impl Stop {
    pub fn name(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::IterationBudget => "iteration_budget",
            Stop::TimeBudget => "time_budget",
            Stop::NoImprovement => "no_improvement",
            Stop::NonFinite => "non_finite",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Refinement {
    /// The optimised joints, or the encoder's where the optimisation did not help.
    pub joints: JointSequence,
    pub energy_before: f64,
    pub energy_after: f64,
    /// Energy evaluations (forward and backward passes) spent.
    pub evaluations: usize,
    pub milliseconds: f64,
    pub stop: Stop,
}

#[derive(Module, Debug)]
struct Latent {
    value: Param<Tensor<3>>,
}

/// The frozen decoder on an autodiff device, ready to optimise windows one at a time.
#[derive(Debug)]
pub struct Refiner {
    decoder: VqVae,
    mean: Tensor<1>,
    std: Tensor<1>,
    device: Device,
}

impl Refiner {
    pub fn new(prior: &VqVaeBundle) -> Self {
        let device = Device::flex().autodiff();
        let vector = |values: &[f32]| Tensor::<1>::from_data(TensorData::new(values.to_vec(), [FEATURE_DIM]), &device);
        Self {
            decoder: prior.model.clone().to_device(&device).no_grad(),
            mean: vector(&prior.normaliser.mean),
            std: vector(&prior.normaliser.std),
            device,
        }
    }

    /// Denormalised feature frames `[1, frames, 263]` of a latent.
    fn features(&self, latent: Tensor<3>) -> Tensor<3> {
        self.decoder.decode(latent) * self.std.clone().unsqueeze::<3>() + self.mean.clone().unsqueeze::<3>()
    }

    fn energy(&self, latent: Tensor<3>, anchor: &Tensor<3>, targets: &SensorTargets, weights: &EnergyWeights) -> Tensor<1> {
        let joints = joints_from_features(self.features(latent.clone())).squeeze_dim::<3>(0);
        let (acceleration, orientation) = sensor_terms(&joints, targets);
        let mut energy = acceleration.mul_scalar(weights.acceleration) + orientation.mul_scalar(weights.orientation);
        if weights.latent_anchor > 0.0 {
            energy = energy + (latent - anchor.clone()).powi_scalar(2).mean().mul_scalar(weights.latent_anchor);
        }
        energy
    }

    /// Refines the encoder's `capture` of `window`.
    pub fn refine(&self, capture: &Capture, window: &ImuWindow, calibration: &Calibration, options: &OptimiseOptions) -> Result<Refinement> {
        let started = now_ms();
        let targets = SensorTargets::new(window, calibration, &self.device)?;
        let books = self.decoder.codebooks.len();
        if capture.codes.is_empty() || !capture.codes.len().is_multiple_of(books) {
            return Err(Error::Codes(format!("{} codes do not fill {books} codebooks", capture.codes.len())));
        }
        let tokens = capture.codes.len() / books;
        let channels: usize = self.decoder.codebooks.iter().map(|book| book.dim()).sum();
        if capture.latent.len() != channels * tokens || capture.latent.iter().any(|v| !v.is_finite()) {
            return Err(Error::Codes(format!(
                "the capture's latent has {} values; {channels} channels x {tokens} tokens, all finite, are needed",
                capture.latent.len()
            )));
        }
        let anchor = Tensor::<3>::from_data(TensorData::new(capture.latent.clone(), [1, channels, tokens]), &self.device);
        let evaluations = Cell::new(0usize);
        let energy_of = |latent: Latent| {
            evaluations.set(evaluations.get() + 1);
            let energy = self.energy(latent.value.val(), &anchor, &targets, &options.weights);
            let value = energy.clone().into_scalar::<f32>() as f64;
            (value, GradientsParams::from_grads(energy.backward(), &latent))
        };
        let mut latent = Latent { value: Param::from_tensor(anchor.clone().require_grad()) };
        let energy_before = self.energy(anchor.clone(), &anchor, &targets, &options.weights).into_scalar::<f32>() as f64;
        let per_call = match options.time_budget_ms {
            Some(_) => ITERATIONS_PER_CALL.min(options.iterations.max(1)),
            None => options.iterations.max(1),
        };
        let mut optimiser = LBFGSConfig::new()
            .with_max_iter(per_call)
            .with_max_eval(Some(2 * per_call + 1))
            .with_history_size(options.history)
            .with_tolerance_change(options.tolerance)
            .with_tolerance_grad(options.tolerance)
            .with_line_search_fn(LineSearchFn::StrongWolfe)
            .init();
        let (mut iterations, mut energy_after, mut stop) = (0, energy_before, Stop::IterationBudget);
        while iterations < options.iterations {
            let previous = energy_after;
            (latent, energy_after) = optimiser.step(1.0, latent, energy_of);
            iterations += per_call;
            if !energy_after.is_finite() {
                stop = Stop::NonFinite;
                break;
            }
            if (previous - energy_after).abs() <= options.tolerance {
                stop = Stop::Converged;
                break;
            }
            if options.time_budget_ms.is_some_and(|budget| now_ms() - started >= budget) {
                stop = Stop::TimeBudget;
                break;
            }
        }
        if stop != Stop::NonFinite && energy_after >= energy_before {
            stop = Stop::NoImprovement;
        }
        let joints = match stop {
            Stop::NonFinite | Stop::NoImprovement => capture.joints.clone(),
            // A latent that decodes to non-finite motion keeps the encoder's result.
            _ => match self.joints(latent.value.val().detach()) {
                Ok(joints) => joints,
                Err(_) => {
                    stop = Stop::NonFinite;
                    capture.joints.clone()
                }
            },
        };
        Ok(Refinement { joints, energy_before, energy_after, evaluations: evaluations.get(), milliseconds: now_ms() - started, stop })
    }

    /// The joints of a latent through the same recovery as plain capture.
    fn joints(&self, latent: Tensor<3>) -> Result<JointSequence> {
        let features = self.features(latent);
        let [_, frames, _] = features.dims();
        let values: Vec<f32> = features.into_data().convert::<f32>().try_into_vec().map_err(|e| Error::Model(format!("{e:?}")))?;
        recover_joints(&Features::new(frames, values)?, MOTION_FPS)
    }
}
