//! How a device sits on its bone: which way its axes point (Android and the W3C's device frame:
//! x to the screen's right, y to its top, z out of the screen). A calibration pose fixes a
//! device's tilt but not its heading (without a magnetometer each orientation filter's heading
//! is its own), so calibration takes the heading that best matches the mounting.

use glam::{Mat3, Vec3};
use serde::Deserialize;
use serde::de::IntoDeserializer;

use super::Slot;
use crate::{Error, Result};

/// A device's placement on its slot's bone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mounting {
    /// A phone in a front trouser pocket (or strapped to the head): top up, screen facing out.
    TopUpScreenOut,
    /// Top up, screen facing the leg.
    TopUpScreenIn,
    /// Upside down, screen facing out.
    TopDownScreenOut,
    /// Upside down, screen facing the leg.
    TopDownScreenIn,
    /// A watch on the back of the wrist, worn the usual way: its face out when the arm hangs,
    /// its 3 o'clock side towards the hand on the left wrist and towards the elbow on the right.
    Watch,
    /// Any device, by the axis that points down its bone (towards the knee, the hand or, on the
    /// head, the chin) and the axis that points out of the body (forward on a thigh or the head,
    /// out of the side on a hanging arm).
    Axes { down: DeviceAxis, out: DeviceAxis },
}

/// One of a device's axes, signed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum DeviceAxis {
    #[serde(rename = "+x")]
    PlusX,
    #[serde(rename = "-x")]
    MinusX,
    #[serde(rename = "+y")]
    PlusY,
    #[serde(rename = "-y")]
    MinusY,
    #[serde(rename = "+z")]
    PlusZ,
    #[serde(rename = "-z")]
    MinusZ,
}

impl DeviceAxis {
    fn vector(self) -> Vec3 {
        match self {
            DeviceAxis::PlusX => Vec3::X,
            DeviceAxis::MinusX => Vec3::NEG_X,
            DeviceAxis::PlusY => Vec3::Y,
            DeviceAxis::MinusY => Vec3::NEG_Y,
            DeviceAxis::PlusZ => Vec3::Z,
            DeviceAxis::MinusZ => Vec3::NEG_Z,
        }
    }
}

/// A unit variant of `T` by its serde name (a preset's or an axis's, as the page writes it).
fn by_name<'a, T: Deserialize<'a>>(name: &'a str) -> Option<T> {
    T::deserialize(IntoDeserializer::<serde::de::value::Error>::into_deserializer(name)).ok()
}

impl std::str::FromStr for Mounting {
    type Err = Error;

    /// A preset's name (`top-up-screen-out`, ..., `watch`) or `down:+x,out:-y`.
    fn from_str(text: &str) -> Result<Self> {
        let axes = || {
            let (down, out) = text.strip_prefix("down:")?.split_once(",out:")?;
            Some(Mounting::Axes { down: by_name(down)?, out: by_name(out)? })
        };
        let mounting = by_name(text).or_else(axes).ok_or_else(|| {
            Error::Shape(format!("mounting '{text}' is neither a preset (top-up-screen-out, top-up-screen-in, top-down-screen-out, top-down-screen-in, watch) nor down:<axis>,out:<axis> with axes +x, -x, +y, -y, +z, -z"))
        })?;
        mounting.check()?;
        Ok(mounting)
    }
}

impl Mounting {
    /// What a device in `slot` is taken to be unless told: a watch on a wrist, a phone top up
    /// with its screen out elsewhere.
    pub fn usual(slot: Slot) -> Self {
        match slot {
            Slot::LeftWrist | Slot::RightWrist => Mounting::Watch,
            Slot::LeftHip | Slot::RightHip | Slot::Head => Mounting::TopUpScreenOut,
        }
    }

    /// Refuses axes that are not at right angles (down and out along one line).
    pub fn check(self) -> Result<()> {
        match self {
            Mounting::Axes { down, out } if down.vector().dot(out.vector()) != 0.0 => {
                Err(Error::Shape(format!("a mounting's down ({down:?}) and out ({out:?}) axes must be at right angles")))
            }
            _ => Ok(()),
        }
    }

    /// The device's axes in its bone's frame (`R_device = R_bone * M`, the calibration's
    /// convention), the bone at rest: the body facing +Z, its left +X, limbs hanging.
    pub fn device_in_bone(self, slot: Slot) -> Mat3 {
        let phone = Mat3::IDENTITY;
        let half_turn = |axis: Vec3| Mat3::from_axis_angle(axis, std::f32::consts::PI);
        match (self, slot) {
            (Mounting::Axes { down, out }, _) => {
                // The bone's down and out directions, in the bone's frame.
                let out_of_body = match slot {
                    Slot::LeftWrist => Vec3::X,
                    Slot::RightWrist => Vec3::NEG_X,
                    _ => Vec3::Z,
                };
                let (down, out) = (down.vector(), out.vector());
                // The rotation taking the device's (down, out, down x out) to the bone's.
                let device = Mat3::from_cols(down, out, down.cross(out));
                let bone = Mat3::from_cols(Vec3::NEG_Y, out_of_body, Vec3::NEG_Y.cross(out_of_body));
                // M maps device coordinates to bone coordinates: M * down = -Y, M * out = out_of_body.
                bone * device.transpose()
            }
            (Mounting::TopUpScreenOut, _) => phone,
            (Mounting::TopDownScreenOut, _) => half_turn(Vec3::Z),
            (Mounting::TopUpScreenIn, _) => half_turn(Vec3::Y),
            (Mounting::TopDownScreenIn, _) => half_turn(Vec3::X),
            // The hanging arm's back of the hand faces out of the body's side; 12 o'clock points
            // back.
            (Mounting::Watch, Slot::RightWrist) => Mat3::from_cols(Vec3::Y, Vec3::NEG_Z, Vec3::NEG_X),
            (Mounting::Watch, _) => Mat3::from_cols(Vec3::NEG_Y, Vec3::NEG_Z, Vec3::X),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn every_mounting_is_a_rotation() {
        let all = [Mounting::TopUpScreenOut, Mounting::TopUpScreenIn, Mounting::TopDownScreenOut, Mounting::TopDownScreenIn, Mounting::Watch];
        for mounting in all {
            for slot in Slot::ALL {
                let m = mounting.device_in_bone(slot);
                assert!((m.transpose() * m - Mat3::IDENTITY).abs_diff_eq(Mat3::ZERO, 1e-6) && (m.determinant() - 1.0).abs() < 1e-6, "{mounting:?} on {slot:?}");
            }
        }
        // A watch's hand side: down the hanging left forearm, up the right one.
        assert!(Mounting::Watch.device_in_bone(Slot::LeftWrist).x_axis.abs_diff_eq(Vec3::NEG_Y, 1e-6));
        assert!(Mounting::Watch.device_in_bone(Slot::RightWrist).x_axis.abs_diff_eq(Vec3::Y, 1e-6));
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn the_presets_are_their_axes() {
        let same = |preset: Mounting, axes: &str, slot: Slot| {
            let axes: Mounting = axes.parse().unwrap();
            assert!(preset.device_in_bone(slot).abs_diff_eq(axes.device_in_bone(slot), 1e-6), "{preset:?} on {slot:?} is not {axes:?}");
        };
        same(Mounting::TopUpScreenOut, "down:-y,out:+z", Slot::RightHip);
        same(Mounting::TopDownScreenIn, "down:+y,out:-z", Slot::LeftHip);
        same(Mounting::TopUpScreenIn, "down:-y,out:-z", Slot::Head);
        same(Mounting::Watch, "down:+x,out:+z", Slot::LeftWrist);
        same(Mounting::Watch, "down:-x,out:+z", Slot::RightWrist);
        assert_eq!("watch".parse::<Mounting>().unwrap(), Mounting::Watch);
        for bad in ["down:+x,out:-x", "down:+w,out:+y", "sideways", ""] {
            assert!(bad.parse::<Mounting>().unwrap_err().to_string().contains("mounting") || bad.contains("-x"), "{bad}");
        }
        assert!("down:+x,out:-x".parse::<Mounting>().unwrap_err().to_string().contains("right angles"));
    }
}
