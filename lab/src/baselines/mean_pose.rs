//! The floor baseline: the training set's mean canonical window, whatever the sensors say.

use glam::Vec3;

use ego4o::motion::JointSequence;
use ego4o::sensors::ImuWindow;
use ego4o::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct MeanPose {
    pub joints: JointSequence,
}

impl MeanPose {
    /// The frame-by-frame mean of canonical windows of one length.
    pub fn fit(windows: &[JointSequence]) -> Result<Self> {
        let first = windows.first().ok_or_else(|| Error::Shape("no windows to average".into()))?;
        let mut sum = vec![Vec3::ZERO; first.positions().len()];
        for window in windows {
            if window.positions().len() != sum.len() {
                return Err(Error::Shape("windows to average differ in length".into()));
            }
            for (total, p) in sum.iter_mut().zip(window.positions()) {
                *total += *p;
            }
        }
        let n = windows.len() as f32;
        Ok(Self { joints: JointSequence::new(first.fps, sum.into_iter().map(|p| p / n).collect())? })
    }

    /// The mean window for each input window (checked as any capture input is).
    pub fn capture(&self, windows: &[ImuWindow]) -> Result<Vec<JointSequence>> {
        windows
            .iter()
            .map(|window| {
                window.validate()?;
                if window.frames != self.joints.frames() {
                    return Err(Error::Shape(format!(
                        "a window of {} frames; the mean pose has {}",
                        window.frames,
                        self.joints.frames()
                    )));
                }
                Ok(self.joints.clone())
            })
            .collect()
    }
}
