//! Sensors: the five IMU slots, virtual IMUs synthesised from motion, the noise model that makes
//! them look like real devices, and device-to-bone calibration.

pub mod calibration;
pub mod noise;
pub mod slot;
pub mod virtual_imu;

pub use slot::Slot;
pub use virtual_imu::{ImuSignal, ImuWindow};
