//! Sensors: the five IMU slots, virtual IMUs synthesised from motion, and the noise model that
//! makes them look like real devices.

pub mod noise;
pub mod slot;
pub mod virtual_imu;

pub use slot::Slot;
pub use virtual_imu::{ImuSignal, ImuWindow};
