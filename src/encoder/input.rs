//! IMU windows to the encoder's token inputs: for each body-part row and token, the frames'
//! acceleration (divided by 30 m/s^2, as the peers normalise) and 6D rotation.

use super::{PART_ROWS, part_of};
use crate::motion::representation::BodyPart;
use crate::sensors::{ImuWindow, Slot};
use crate::{Error, Result};

/// Peers divide acceleration by this before the network (m/s^2).
pub const ACCELERATION_SCALE: f32 = 30.0;

/// Token inputs of one window, `[6 rows][tokens][frames_per_token * 9]` flattened, and the
/// presence of a device in each row.
pub struct TokenInputs {
    pub values: Vec<f32>,
    pub present: [f32; PART_ROWS],
}

fn row_of(slot: Slot) -> usize {
    let part = part_of(slot);
    BodyPart::ALL.iter().position(|p| *p == part).expect("every slot has a part")
}

pub fn token_inputs(window: &ImuWindow, tokens: usize, frames_per_token: usize) -> Result<TokenInputs> {
    window.validate()?;
    if window.frames != tokens * frames_per_token {
        return Err(Error::Shape(format!(
            "a window of {} frames; the encoder takes {} ({} tokens of {})",
            window.frames,
            tokens * frames_per_token,
            tokens,
            frames_per_token
        )));
    }
    let per_token = 9 * frames_per_token;
    let mut values = vec![0.0; PART_ROWS * tokens * per_token];
    let mut present = [0.0; PART_ROWS];
    for slot in window.slots() {
        let signal = window.signals[slot].as_ref().expect("listed slots are present");
        let row = row_of(slot);
        present[row] = 1.0;
        for frame in 0..window.frames {
            let at = (row * tokens + frame / frames_per_token) * per_token + (frame % frames_per_token) * 9;
            let a = signal.acceleration[frame] / ACCELERATION_SCALE;
            let r = signal.orientation[frame];
            values[at..at + 9].copy_from_slice(&[
                a.x, a.y, a.z, r.x_axis.x, r.x_axis.y, r.x_axis.z, r.y_axis.x, r.y_axis.y, r.y_axis.z,
            ]);
        }
    }
    Ok(TokenInputs { values, present })
}
