//! sp-sw-har (`shared/data/sp-sw-har`): a phone in a trouser pocket and a smartwatch recorded
//! together, each row the accelerometer with gravity (m/s^2), the gyroscope (rad/s), a UNIX
//! millisecond timestamp and the activity at that moment. Every execution runs seated, standing
//! up, walking, turning, walking back, turning, sitting down, seated.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Serialize;

use super::utd_mhad::InertialSample;
use ego4o::sensors::mounting::Mounting;
use crate::Result;

const HEADER: &str = "x_acc,y_acc,z_acc,x_gyro,y_gyro,z_gyro,timestamp,label";

/// The labelled activities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Activity {
    Seated,
    StandingUp,
    Walking,
    Turning,
    SittingDown,
}

impl Activity {
    pub const ALL: [Activity; 5] = [Activity::Seated, Activity::StandingUp, Activity::Walking, Activity::Turning, Activity::SittingDown];

    /// The label as the files and the report spell it.
    pub fn label(self) -> &'static str {
        match self {
            Activity::Seated => "SEATED",
            Activity::StandingUp => "STANDING_UP",
            Activity::Walking => "WALKING",
            Activity::Turning => "TURNING",
            Activity::SittingDown => "SITTING_DOWN",
        }
    }

    fn parse(label: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.label() == label)
    }
}

/// Which device of an execution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Device {
    Phone,
    Watch,
}

/// One row: the sample and the activity labelled at its time.
#[derive(Clone, Copy, Debug)]
pub struct LabelledSample {
    pub sample: InertialSample,
    pub activity: Activity,
}

/// One execution as `executions_info.csv` lists it.
#[derive(Clone, Debug)]
pub struct Execution {
    /// `s01_01`, ...
    pub id: String,
    /// How the phone sat in the pocket (`front` is screen out, `back` screen towards the leg,
    /// `_inv` upside down).
    pub phone: Mounting,
}

/// The executions listed in `executions_info.csv` under `root`; an unknown phone orientation is
/// an error naming the line.
pub fn executions(root: &Path) -> Result<Vec<Execution>> {
    let path = root.join("executions_info.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e} (run scripts/unpack-data)", path.display()))?;
    text.lines()
        .enumerate()
        .skip(1)
        .filter(|(_, line)| !line.is_empty())
        .map(|(index, line)| {
            let mut fields = line.split(',');
            let (id, orientation) = (fields.next().unwrap_or_default(), fields.next().unwrap_or_default());
            let phone = match orientation {
                "front" => Mounting::TopUpScreenOut,
                "front_inv" => Mounting::TopDownScreenOut,
                "back" => Mounting::TopUpScreenIn,
                "back_inv" => Mounting::TopDownScreenIn,
                _ => return Err(format!("{} line {}: unknown phone orientation '{orientation}'", path.display(), index + 1).into()),
            };
            Ok(Execution { id: id.to_string(), phone })
        })
        .collect()
}

/// The CSV of one device of an execution.
pub fn device_file(root: &Path, execution: &str, device: Device) -> PathBuf {
    let suffix = match device {
        Device::Phone => "sp",
        Device::Watch => "sw",
    };
    root.join(execution.get(..3).unwrap_or(execution)).join(format!("{execution}_{suffix}.csv"))
}

/// Reads one device's rows; a file of another layout, a bad number or an unknown label is an
/// error naming the file and line.
pub fn read_device(path: &Path) -> Result<Vec<LabelledSample>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_device(&text, &path.display().to_string())
}

/// [`read_device`] on a file's text; errors name the file as `name`.
pub fn parse_device(text: &str, name: &str) -> Result<Vec<LabelledSample>> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    if header != HEADER {
        return Err(format!("{name}: line 1 is '{header}', not the sp-sw-har header").into());
    }
    lines
        .enumerate()
        .filter(|(_, line)| !line.is_empty())
        .map(|(index, line)| {
            let at = || format!("{name} line {}", index + 2);
            let fields: Vec<&str> = line.split(',').collect();
            let (label, values) = fields.split_last().ok_or_else(|| format!("{}: empty row", at()))?;
            let numbers: Vec<f64> = values.iter().map(|v| v.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|e| format!("{}: {e}", at()))?;
            if numbers.len() != 7 || numbers.iter().any(|v| !v.is_finite()) {
                return Err(format!("{}: needs 7 finite numbers and a label", at()).into());
            }
            let activity = Activity::parse(label).ok_or_else(|| format!("{}: unknown activity '{label}'", at()))?;
            let vector = |i: usize| Vec3::new(numbers[i] as f32, numbers[i + 1] as f32, numbers[i + 2] as f32);
            Ok(LabelledSample { sample: InertialSample { time_ms: numbers[6], acceleration: vector(0), rate: vector(3) }, activity })
        })
        .collect()
}
