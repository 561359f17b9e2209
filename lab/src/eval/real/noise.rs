//! How real devices read at rest (`eval noise`): still stretches of UTD-MHAD's adaptation subjects
//! (1-4) and of sp-sw-har's phone and watch, measured for the noise model that training gives the
//! virtual IMUs ([`NoiseModel::real_devices`]), and the orientation filter's heading drift over
//! them with and without its gyroscope bias learning.

use std::path::PathBuf;

use glam::{Quat, Vec3};
use serde::Serialize;

use super::{holds_still, std};
use crate::Result;
use crate::data::sp_sw_har::{self, Device};
use crate::data::utd_mhad::{self, InertialSample};
use crate::report::{OrderedMap, command, table, write_report};
use ego4o::sensors::noise::NoiseModel;
use ego4o::sensors::orientation_filter::OrientationFilter;
use ego4o::sensors::stream::GRAVITY;

/// Recordings are cut into stretches this long, ms (UTD-MHAD's trials are 2 to 6 s long and
/// seldom still for a whole second)...
const STRETCH_MS: f64 = 500.0;
/// ...and a stretch is still when its mean rate is under this (bias included), rad/s...
const STILL_RATE: f32 = 0.15;
/// ...and its acceleration's magnitude varies less than this (std), m/s^2.
const STILL_ACCELERATION_STD: f32 = 0.2;
/// Fewer samples than this do not make a stretch (a gap in the recording).
const MIN_STRETCH_SAMPLES: usize = 10;
/// Heading drift is measured on stretches that follow this many still stretches, once the
/// filter has had a second of stillness to learn the bias in (the library's filter starts after
/// half a second still and follows with a one-second time constant).
const SETTLED_AFTER: usize = 2;

/// The real devices measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RealDevice {
    /// UTD-MHAD's IMU on the right wrist (actions 1-21).
    UtdWrist,
    /// UTD-MHAD's IMU on the right thigh (actions 22-27).
    UtdThigh,
    /// sp-sw-har's phone in a trouser pocket.
    PhonePocket,
    /// sp-sw-har's smartwatch.
    Watch,
}

impl RealDevice {
    pub const ALL: [RealDevice; 4] = [RealDevice::UtdWrist, RealDevice::UtdThigh, RealDevice::PhonePocket, RealDevice::Watch];

    /// The report's key.
    pub fn key(self) -> &'static str {
        match self {
            RealDevice::UtdWrist => "utd_wrist",
            RealDevice::UtdThigh => "utd_thigh",
            RealDevice::PhonePocket => "phone_pocket",
            RealDevice::Watch => "watch",
        }
    }
}

/// What `eval noise` reads and writes.
///
/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct NoiseOptions {
    /// The unpacked UTD-MHAD folder (`inertial/`, `skeleton/`).
    #[arg(long, default_value = "data/utd-mhad")]
    pub utd: PathBuf,
    /// UTD-MHAD subjects measured: its adaptation subjects (5 and 6 stay for validation).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4")]
    pub subjects: Vec<u32>,
    /// The unpacked sp-sw-har folder (`executions_info.csv`, `sNN/`).
    #[arg(long, default_value = "data/sp-sw-har/DATA")]
    pub spsw: PathBuf,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    #[arg(long, default_value = "noise")]
    pub name: String,
}

/// One device's still stretches: medians over them.
#[derive(Clone, Debug, Default, Serialize)]
pub struct DeviceNoise {
    pub recordings: usize,
    pub still_stretches: usize,
    /// Still stretches after [`SETTLED_AFTER`] still ones: the heading drift's.
    pub settled_stretches: usize,
    /// Std of each acceleration axis within a stretch, averaged over the axes, m/s^2.
    pub acceleration_noise_m_s2: f64,
    /// The acceleration's magnitude minus gravity's (the accelerometer's scale and bias error
    /// along gravity), m/s^2, signed.
    pub acceleration_offset_m_s2: f64,
    /// Std of each gyroscope axis within a stretch, averaged over the axes, rad/s.
    pub gyroscope_noise_rad_s: f64,
    /// The magnitude of the gyroscope's mean within a stretch: its bias at rest, rad/s.
    pub gyroscope_bias_rad_s: f64,
    /// The filter's orientation about the stretch's own steady turn from its first to its last
    /// sample (RMS), degrees.
    pub orientation_jitter_deg: f64,
    /// How fast the filter's heading turns over a settled stretch, integrating the gyroscope as
    /// read, degrees/s.
    pub heading_drift_deg_s: f64,
    /// The same with the filter's bias learning (the library's default).
    pub heading_drift_bias_learnt_deg_s: f64,
}

/// `reports/noise.json`.
#[derive(Clone, Debug, Serialize)]
pub struct NoiseReport {
    pub utd_subjects: Vec<u32>,
    pub spsw_executions: usize,
    /// Per [`RealDevice::key`].
    pub devices: OrderedMap<String, DeviceNoise>,
    /// The noise model fitted from the devices ([`fit`]), which `NoiseModel::real_devices` holds.
    pub fitted: NoiseModel,
}

/// One still stretch's measures, in [`DeviceNoise`]'s order, and whether it is settled.
type Measures = ([f64; 7], bool);

/// The still stretches of one recording.
fn still_stretches(samples: &[InertialSample]) -> Result<Vec<Measures>> {
    let orientations = |mut filter: OrientationFilter| -> Result<Vec<Quat>> {
        samples.iter().map(|s| filter.update(s.time_ms, s.acceleration, s.rate).map_err(Into::into)).collect()
    };
    let (raw, learnt) = (orientations(OrientationFilter::without_bias_learning())?, orientations(OrientationFilter::default())?);
    let (mut stretches, mut still_before) = (Vec::new(), 0);
    let mut start = 0;
    while let Some(length) = samples[start..].iter().position(|s| s.time_ms >= samples[start].time_ms + STRETCH_MS) {
        let range = start..start + length;
        start += length;
        let stretch = &samples[range.clone()];
        if stretch.len() < MIN_STRETCH_SAMPLES || !holds_still(stretch, STILL_RATE, STILL_ACCELERATION_STD) {
            still_before = 0;
            continue;
        }
        stretches.push((measure(stretch, &raw[range.clone()], &learnt[range]), still_before >= SETTLED_AFTER));
        still_before += 1;
    }
    Ok(stretches)
}


/// Per-axis std averaged over the axes, and the mean.
fn spread(values: impl Iterator<Item = Vec3> + Clone) -> (f64, Vec3) {
    let axes: [Vec<f32>; 3] = std::array::from_fn(|axis| values.clone().map(|v| v[axis]).collect());
    let n = axes[0].len() as f32;
    let mean = Vec3::from_array(std::array::from_fn(|axis| axes[axis].iter().sum::<f32>() / n));
    (axes.iter().map(|a| std(a) as f64).sum::<f64>() / 3.0, mean)
}

/// The turn about the earth's vertical (the filter's Z) from `from` to `to`, radians.
fn heading_turn(from: Quat, to: Quat) -> f64 {
    let change = to * from.inverse();
    (2.0 * change.z.atan2(change.w)) as f64
}

fn measure(stretch: &[InertialSample], raw: &[Quat], learnt: &[Quat]) -> [f64; 7] {
    let (acceleration_noise, mean_acceleration) = spread(stretch.iter().map(|s| s.acceleration));
    let (gyroscope_noise, mean_rate) = spread(stretch.iter().map(|s| s.rate));
    let seconds = (stretch[stretch.len() - 1].time_ms - stretch[0].time_ms) / 1000.0;
    let last = stretch.len() - 1;
    let jitter = (learnt
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let steady = learnt[0].slerp(learnt[last], i as f32 / last as f32);
            (q.angle_between(steady) as f64).to_degrees().powi(2)
        })
        .sum::<f64>()
        / stretch.len() as f64)
        .sqrt();
    let drift = |orientations: &[Quat]| heading_turn(orientations[0], orientations[last]).to_degrees().abs() / seconds;
    [
        acceleration_noise,
        (mean_acceleration.length() - GRAVITY) as f64,
        gyroscope_noise,
        mean_rate.length() as f64,
        jitter,
        drift(raw),
        drift(learnt),
    ]
}

fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn summarise(recordings: usize, stretches: &[Measures]) -> DeviceNoise {
    // The last two measures, the heading drifts, over settled stretches only.
    let column = |k: usize| median(stretches.iter().filter(|(_, settled)| *settled || k < 5).map(|(m, _)| m[k]).collect());
    DeviceNoise {
        recordings,
        still_stretches: stretches.len(),
        settled_stretches: stretches.iter().filter(|(_, settled)| *settled).count(),
        acceleration_noise_m_s2: column(0),
        acceleration_offset_m_s2: column(1),
        gyroscope_noise_rad_s: column(2),
        gyroscope_bias_rad_s: column(3),
        orientation_jitter_deg: column(4),
        heading_drift_deg_s: column(5),
        heading_drift_bias_learnt_deg_s: column(6),
    }
}

/// The noise model for training from the measured devices: each measured term the mean of the
/// devices' medians, over the devices that have it (the acceleration bias the size of the offset
/// along gravity, the only axis a device at rest shows it on); the terms no still stretch can
/// show (the mounting and heading offsets, lost samples) stay those of
/// [`NoiseModel::consumer_devices`].
pub fn fit(devices: &[&DeviceNoise]) -> NoiseModel {
    let mean = |f: fn(&DeviceNoise) -> f64| {
        let known: Vec<f64> = devices.iter().map(|d| f(d)).filter(|v| v.is_finite()).collect();
        (known.iter().sum::<f64>() / known.len().max(1) as f64) as f32
    };
    // To 1/100 or 1/20 of the unit, by division, so 0.09 is the f32 literal 0.09.
    let round = |value: f32, per_unit: f32| (value * per_unit).round() / per_unit;
    NoiseModel {
        acceleration_noise: round(mean(|d| d.acceleration_noise_m_s2), 100.0),
        acceleration_bias: round(mean(|d| d.acceleration_offset_m_s2.abs()), 100.0),
        orientation_noise_deg: round(mean(|d| d.orientation_jitter_deg), 20.0),
        heading_drift_deg_s: round(mean(|d| d.heading_drift_bias_learnt_deg_s), 20.0),
        ..NoiseModel::consumer_devices()
    }
}

/// Measures both data sets' devices and writes `<name>.json` and `.md`.
pub fn run(options: &NoiseOptions) -> Result<NoiseReport> {
    let mut by_device: Vec<(RealDevice, usize, Vec<Measures>)> = RealDevice::ALL.iter().map(|&d| (d, 0, Vec::new())).collect();
    let mut add = |device: RealDevice, samples: &[InertialSample]| -> Result<()> {
        let entry = by_device.iter_mut().find(|(d, _, _)| *d == device).expect("every device has an entry");
        entry.1 += 1;
        entry.2.extend(still_stretches(samples)?);
        Ok(())
    };
    for trial in utd_mhad::trials(&options.utd, &options.subjects)? {
        let device = if trial.action <= 21 { RealDevice::UtdWrist } else { RealDevice::UtdThigh };
        add(device, &trial.load()?.inertial)?;
    }
    let executions = sp_sw_har::executions(&options.spsw)?;
    for execution in &executions {
        for (device, real) in [(Device::Phone, RealDevice::PhonePocket), (Device::Watch, RealDevice::Watch)] {
            let rows = sp_sw_har::read_device(&sp_sw_har::device_file(&options.spsw, &execution.id, device))?;
            add(real, &rows.iter().map(|r| r.sample).collect::<Vec<_>>())?;
        }
    }
    let devices = OrderedMap(by_device.iter().map(|(device, recordings, stretches)| (device.key().to_string(), summarise(*recordings, stretches))).collect());
    let fitted = fit(&devices.values().collect::<Vec<_>>());
    let report = NoiseReport { utd_subjects: options.subjects.clone(), spsw_executions: executions.len(), devices, fitted };
    write_report(&options.reports, &options.name, &report, &report.markdown())?;
    println!("{}", report.markdown());
    Ok(report)
}

impl NoiseReport {
    pub fn markdown(&self) -> String {
        let rows: Vec<Vec<String>> = self
            .devices
            .iter()
            .map(|(key, d)| {
                vec![
                    key.clone(),
                    format!("{} / {} / {}", d.recordings, d.still_stretches, d.settled_stretches),
                    format!("{:.3}", d.acceleration_noise_m_s2),
                    format!("{:+.3}", d.acceleration_offset_m_s2),
                    format!("{:.4}", d.gyroscope_noise_rad_s),
                    format!("{:.4}", d.gyroscope_bias_rad_s),
                    format!("{:.2}", d.orientation_jitter_deg),
                    format!("{:.2}", d.heading_drift_deg_s),
                    format!("{:.2}", d.heading_drift_bias_learnt_deg_s),
                ]
            })
            .collect();
        let f = &self.fitted;
        format!(
            "# Real devices at rest\n\nGenerated by `{}`: every recording of UTD-MHAD subjects {:?} (its adaptation subjects) and of \
             sp-sw-har's {} executions, cut into {} s stretches; a stretch is still when its mean rate is under {STILL_RATE} rad/s \
             (bias included) and its acceleration's magnitude varies by less than {STILL_ACCELERATION_STD} m/s^2 (std). Medians over \
             the still stretches. Heading drift: the orientation filter's turn about the vertical over a settled stretch \
             (one after {SETTLED_AFTER} still ones), integrating the gyroscope as read, and with the filter's bias learning (the \
             library's default). A stretch still by these thresholds may still turn slowly (a seated person's pocket), which no \
             bias learning removes.\n\n{}\n\
             Fitted for training (`NoiseModel::real_devices`, the mean of the devices' medians): acceleration noise {:.2} m/s^2, \
             acceleration bias {:.2} m/s^2, orientation noise {:.2} degrees, heading drift up to {:.2} degrees/s; the device-to-bone \
             offset ({} degrees), heading offset ({} degrees) and lost samples ({}) cannot be seen at rest and stay those of \
             `NoiseModel::consumer_devices`.\n",
            command("eval", "noise"),
            self.utd_subjects,
            self.spsw_executions,
            STRETCH_MS / 1000.0,
            table(
                &["device", "recordings / still / settled stretches", "acc noise (m/s^2)", "acc offset (m/s^2)", "gyro noise (rad/s)", "gyro bias (rad/s)", "orientation jitter (deg)", "heading drift (deg/s)", "with bias learnt"],
                &rows
            ),
            f.acceleration_noise,
            f.acceleration_bias,
            f.orientation_noise_deg,
            f.heading_drift_deg_s,
            f.device_offset_deg,
            f.heading_offset_deg,
            f.drop_probability,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest(seconds: usize, bias: Vec3) -> Vec<InertialSample> {
        (0..seconds * 50).map(|i| InertialSample { time_ms: i as f64 * 20.0, acceleration: Vec3::new(0.0, 0.0, GRAVITY + 0.2), rate: bias }).collect()
    }

    #[test]
    fn a_device_at_rest_shows_its_bias_and_offset() {
        let bias = Vec3::new(0.0, 0.0, 0.03);
        let stretches = still_stretches(&at_rest(10, bias)).unwrap();
        assert_eq!(stretches.len(), 19, "the last half second has no sample past it to close it");
        assert_eq!(stretches.iter().filter(|(_, settled)| *settled).count(), 17);
        let (last, _) = stretches.last().unwrap();
        assert!((last[1] - 0.2).abs() < 1e-4, "offset {}", last[1]);
        assert!((last[3] - 0.03).abs() < 1e-6, "bias {}", last[3]);
        // Integrated as read, the heading turns at the bias; once learnt, it stops.
        assert!((last[5] - 0.03f64.to_degrees()).abs() < 0.02, "raw drift {}", last[5]);
        assert!(last[6] < 0.1, "learnt drift {}", last[6]);
    }

    #[test]
    fn moving_stretches_are_left_out() {
        let mut samples = at_rest(4, Vec3::ZERO);
        for s in &mut samples[50..100] {
            s.rate = Vec3::new(1.0, 0.0, 0.0);
        }
        let stretches = still_stretches(&samples).unwrap();
        assert_eq!(stretches.len(), 5, "two of the eight half-seconds move; the last is not closed");
        assert!(!stretches[2].1, "stillness starts again after the motion");
    }
}
