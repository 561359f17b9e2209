//! Resampling one device's timestamped samples onto the motion's frame times: events jitter and
//! drop, so frames are interpolated on timestamps (linear for acceleration, slerp for
//! orientation), never counted from events; a hole longer than the allowed gap is reported, not
//! bridged.

use std::collections::VecDeque;

use glam::{Quat, Vec3};

use crate::{Error, Result};

/// A sample already in the model's world (see [`super::stream::StreamFormat::convert`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldSample {
    pub time_ms: f64,
    pub acceleration: Vec3,
    pub orientation: Quat,
}

/// What one device says at a frame time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AtTime {
    Sample(WorldSample),
    /// No sample yet at or after the time: wait for more.
    NotYet,
    /// The samples around the time are further apart than the allowed gap.
    Gap { from_ms: f64, to_ms: f64 },
}

/// The largest timestamp magnitude taken, ms: 1e13 is three centuries from the Unix epoch (today
/// is about 1.8e12). Beyond it a 50 ms frame step vanishes in the float's rounding, and a session
/// would make frames at one time for ever (found by fuzzing: a first sample at -1e300).
pub const MAX_TIMESTAMP_MS: f64 = 1e13;
/// The furthest a sample may be ahead of the previous one: an hour. Farther is a clock fault or a
/// hostile push; refused (nothing kept), it cannot make a session bridge or skip years of frames.
pub const MAX_JUMP_MS: f64 = 3_600_000.0;
/// The most samples a device's buffer holds: five minutes at 100 Hz. Frames are made (and old
/// samples forgotten) by the session's `step()`; a page that never calls it gets an error, not an
/// ever-growing heap.
pub const MAX_BUFFERED_SAMPLES: usize = 30_000;

/// One device's recent samples, oldest first.
#[derive(Clone, Debug, Default)]
pub struct SampleBuffer {
    samples: VecDeque<WorldSample>,
}

impl SampleBuffer {
    /// Appends a sample, refusing one earlier than the last. One with the same timestamp (devices
    /// deliver batches stamped alike) is averaged into the last.
    pub fn push(&mut self, sample: WorldSample) -> Result<()> {
        if !sample.time_ms.is_finite() || sample.time_ms.abs() > MAX_TIMESTAMP_MS {
            return Err(Error::Stream(format!(
                "timestamp {} is not a time in milliseconds (since an epoch or a page load, within 1e13)",
                sample.time_ms
            )));
        }
        let full = self.samples.len() >= MAX_BUFFERED_SAMPLES;
        match self.samples.back_mut() {
            Some(last) if sample.time_ms < last.time_ms => Err(Error::Stream(format!(
                "timestamp {} ms is before the previous sample's {} ms; give samples in time order",
                sample.time_ms, last.time_ms
            ))),
            Some(last) if sample.time_ms - last.time_ms > MAX_JUMP_MS => Err(Error::Stream(format!(
                "timestamp {} ms is {:.0} s after the previous sample's {} ms, more than an hour: a clock fault (start a new session after a real pause)",
                sample.time_ms,
                (sample.time_ms - last.time_ms) / 1000.0,
                last.time_ms
            ))),
            Some(last) if sample.time_ms == last.time_ms => {
                last.acceleration = last.acceleration.lerp(sample.acceleration, 0.5);
                last.orientation = last.orientation.slerp(sample.orientation, 0.5);
                Ok(())
            }
            _ if full => Err(Error::Stream(format!(
                "{MAX_BUFFERED_SAMPLES} samples wait for capture; call step() as samples arrive"
            ))),
            _ => {
                self.samples.push_back(sample);
                Ok(())
            }
        }
    }

    pub fn first_time_ms(&self) -> Option<f64> {
        self.samples.front().map(|s| s.time_ms)
    }

    pub fn last_time_ms(&self) -> Option<f64> {
        self.samples.back().map(|s| s.time_ms)
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Drops samples older than `time_ms`, keeping the one just before it for interpolation.
    pub fn forget_before(&mut self, time_ms: f64) {
        while self.samples.len() > 1 && self.samples[1].time_ms <= time_ms {
            self.samples.pop_front();
        }
    }

    /// Samples at or after `since_ms`.
    pub fn since(&self, since_ms: f64) -> impl Iterator<Item = &WorldSample> {
        self.samples.iter().filter(move |s| s.time_ms >= since_ms)
    }

    pub fn clear(&mut self) {
        self.samples.clear();
    }

    /// The device's reading at `time_ms`, interpolated between the samples around it.
    pub fn at(&self, time_ms: f64, max_gap_ms: f64) -> AtTime {
        let Some(after) = self.samples.iter().position(|s| s.time_ms >= time_ms) else {
            return AtTime::NotYet;
        };
        let next = self.samples[after];
        if after == 0 {
            // Before the first sample: usable only if it is within half a gap.
            return match next.time_ms - time_ms <= max_gap_ms / 2.0 {
                true => AtTime::Sample(WorldSample { time_ms, ..next }),
                false => AtTime::Gap { from_ms: time_ms, to_ms: next.time_ms },
            };
        }
        let previous = self.samples[after - 1];
        let span = next.time_ms - previous.time_ms;
        if span > max_gap_ms {
            return AtTime::Gap { from_ms: previous.time_ms, to_ms: next.time_ms };
        }
        let t = ((time_ms - previous.time_ms) / span) as f32;
        AtTime::Sample(WorldSample {
            time_ms,
            acceleration: previous.acceleration.lerp(next.acceleration, t),
            orientation: previous.orientation.slerp(next.orientation, t),
        })
    }

    /// [`Self::at`], its acceleration the mean over the `width_ms` centred on `time_ms` (of the
    /// samples joined linearly): a frame stands for that span, and a device sampling faster than
    /// the frames would otherwise alias its vibration into them (a 25 Hz tremor read at 20 fps is
    /// a 5 Hz swing). Waits for the samples to cover the span's end; the span is cut at the first
    /// sample.
    pub fn over_frame(&self, time_ms: f64, width_ms: f64, max_gap_ms: f64) -> AtTime {
        let half = width_ms / 2.0;
        let centre = self.at(time_ms, max_gap_ms);
        let AtTime::Sample(mut sample) = centre else { return centre };
        match self.at(time_ms + half, max_gap_ms) {
            AtTime::Sample(_) => {}
            other => return other,
        }
        let from = (time_ms - half).max(self.first_time_ms().unwrap_or(time_ms));
        let to = time_ms + half;
        if to - from > 0.0 {
            sample.acceleration = self.mean_acceleration(from, to);
        }
        AtTime::Sample(sample)
    }

    /// The mean of the linearly joined accelerations over `[from_ms, to_ms]`, which the samples
    /// cover: the trapezoids between the span's ends and the samples inside it.
    fn mean_acceleration(&self, from_ms: f64, to_ms: f64) -> Vec3 {
        let value_at = |time: f64| match self.at(time, f64::INFINITY) {
            AtTime::Sample(sample) => sample.acceleration,
            _ => Vec3::ZERO,
        };
        let first = self.samples.partition_point(|s| s.time_ms <= from_ms);
        let inside = self.samples.range(first..).take_while(|s| s.time_ms < to_ms).map(|s| (s.time_ms, s.acceleration));
        let points: Vec<(f64, Vec3)> = std::iter::once((from_ms, value_at(from_ms))).chain(inside).chain(std::iter::once((to_ms, value_at(to_ms)))).collect();
        let area: Vec3 = points.windows(2).map(|pair| (pair[0].1 + pair[1].1) * 0.5 * (pair[1].0 - pair[0].0) as f32).sum();
        area / (to_ms - from_ms) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    fn sample(time_ms: f64, x: f32, angle: f32) -> WorldSample {
        WorldSample { time_ms, acceleration: Vec3::new(x, 0.0, 0.0), orientation: Quat::from_rotation_y(angle) }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn a_frame_averages_its_span_and_waits_for_the_end_of_it() {
        let mut buffer = SampleBuffer::default();
        // At 100 Hz: x alternates +-1 (a 50 Hz buzz) on a ramp of t / 100.
        for i in 0..=12 {
            let t = i as f64 * 10.0;
            buffer.push(sample(t, t as f32 / 100.0 + if i % 2 == 0 { 1.0 } else { -1.0 }, 0.0)).unwrap();
        }
        // 50 ms centred on 60 ms: the buzz averages out, the ramp's mean is its centre value.
        let AtTime::Sample(frame) = buffer.over_frame(60.0, 50.0, 100.0) else { panic!("covered") };
        assert!((frame.acceleration.x - 0.6).abs() < 0.25, "{}", frame.acceleration.x);
        let AtTime::Sample(point) = buffer.at(60.0, 100.0) else { panic!("covered") };
        assert!((point.acceleration.x - 1.6).abs() < 1e-5, "read at a point, the buzz stays");
        // Its span starts at the first sample; it ends past the last one: wait.
        assert!(matches!(buffer.over_frame(0.0, 50.0, 100.0), AtTime::Sample(_)));
        assert_eq!(buffer.over_frame(110.0, 50.0, 100.0), AtTime::NotYet);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn jittered_samples_interpolate_on_their_timestamps() {
        let mut buffer = SampleBuffer::default();
        // A ramp sampled at irregular times: x = t / 100, angle = t / 1000.
        for t in [0.0, 9.0, 23.0, 31.0, 48.0, 52.0, 71.0] {
            buffer.push(sample(t, t as f32 / 100.0, t as f32 / 1000.0)).unwrap();
        }
        for t in [5.0, 25.0, 50.0, 70.0] {
            let AtTime::Sample(s) = buffer.at(t, 100.0) else { panic!("no sample at {t}") };
            assert!((s.acceleration.x - t as f32 / 100.0).abs() < 1e-5);
            assert!((s.orientation.angle_between(Quat::IDENTITY) - t as f32 / 1000.0).abs() < 1e-4);
        }
        assert_eq!(buffer.at(80.0, 100.0), AtTime::NotYet);
        buffer.forget_before(50.0);
        assert_eq!(buffer.len(), 3, "keeps the sample before 50 ms for interpolation");
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn gaps_and_disorder_are_reported() {
        let mut buffer = SampleBuffer::default();
        buffer.push(sample(0.0, 0.0, 0.0)).unwrap();
        buffer.push(sample(900.0, 1.0, 0.0)).unwrap();
        assert_eq!(buffer.at(450.0, 300.0), AtTime::Gap { from_ms: 0.0, to_ms: 900.0 });
        let message = buffer.push(sample(800.0, 0.0, 0.0)).unwrap_err().to_string();
        assert!(message.contains("before the previous"), "{message}");
        // A batch stamped alike is averaged, not refused.
        buffer.push(sample(900.0, 3.0, 0.0)).unwrap();
        assert_eq!(buffer.len(), 2);
        assert_eq!(buffer.last_time_ms(), Some(900.0));
        let AtTime::Sample(last) = buffer.at(900.0, 1000.0) else { panic!("no sample at 900 ms") };
        assert!((last.acceleration.x - 2.0).abs() < 1e-6);
        assert!(buffer.push(sample(f64::NAN, 0.0, 0.0)).is_err());
    }
}
