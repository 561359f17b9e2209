//! Sensors: the five IMU slots, virtual IMUs synthesised from motion, the noise model that makes
//! them look like real devices, device-to-bone calibration, and live device streams (units and
//! formats at the boundary, resampling on timestamps).

pub mod calibration;
pub mod mounting;
pub mod noise;
pub mod orientation_filter;
pub mod resample;
pub mod slot;
pub mod stream;
pub mod virtual_imu;

pub use slot::{PerSlot, Slot};
pub use virtual_imu::{ImuSignal, ImuWindow};
