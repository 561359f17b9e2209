//! Test-time optimisation (the paper's section 3.3): refine the encoder's result so that the
//! decoded motion agrees with what the sensors measured.

pub mod energy;
pub mod kinematics;
pub mod refine;

pub use energy::{EnergyWeights, Residuals, residuals};
pub use refine::{OptimiseOptions, Refinement, Refiner, Stop};
