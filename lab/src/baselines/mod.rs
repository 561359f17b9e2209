//! What Ego4o is compared with: an IMUPoser-style recurrent network and the mean pose.

pub mod imuposer;
pub mod mean_pose;
