//! The streaming session: samples as a phone page would deliver them (device frame, gravity in,
//! jittered 100 Hz timestamps) give the motion the model captures from the same window, calibration
//! undoes a device's mounting and the compass heading, the output is continuous across windows,
//! and bad samples get clear errors. Natively and in wasm under Node.

use ego4o::capture::Pipeline;
use ego4o::sensors::ImuWindow;
use ego4o::sensors::{PerSlot, Slot};
use ego4o::sensors::stream::{GRAVITY, OrientationFormat, StreamFormat, earth_to_world};
use ego4o::capture::session::{CaptureSession, DescriptionSource, Pose, SessionConfig, SessionModels, SessionOptions, SessionOutput};
use glam::{Mat3, Quat, Vec3};
use wasm_bindgen_test::wasm_bindgen_test;

mod common;

use common::{ENCODER, PRIOR, fresh_model, reference, stand_in_feature, stand_in_frame};

/// The fixture's window played forwards, backwards and forwards again (a valid motion: positions,
/// accelerations and orientations all read the same backwards), 190 frames at 20 fps.
fn long_window() -> ImuWindow {
    let (_, window) = reference();
    let order: Vec<usize> = (0..64).chain((1..63).rev()).chain(0..64).collect();
    let mut long = window.clone();
    long.frames = order.len();
    for (signal, original) in long.signals.values_mut().zip(window.signals.values()) {
        if let (Some(signal), Some(original)) = (signal, original) {
            signal.acceleration = order.iter().map(|&f| original.acceleration[f]).collect();
            signal.orientation = order.iter().map(|&f| original.orientation[f]).collect();
        }
    }
    long
}

/// How each device is worn and where the world's north is.
#[derive(Clone, Copy)]
struct Wearing {
    /// Device = bone * mounting.
    mounting: [Mat3; 5],
    /// The body's world turned by this about Y in the earth-derived world.
    turn: Quat,
}

const PLAIN: Wearing = Wearing { mounting: [Mat3::IDENTITY; 5], turn: Quat::IDENTITY };

fn phone_format() -> StreamFormat {
    StreamFormat { includes_gravity: true, orientation: OrientationFormat::QuaternionXyzw, ..StreamFormat::default() }
}

/// One sample of `slot` as the device reports it: acceleration with gravity in the device frame,
/// device-to-earth quaternion `[x, y, z, w]`.
fn device_sample(bone: Mat3, acceleration: Vec3, mounting: Mat3, turn: Quat) -> ([f32; 3], [f32; 4]) {
    let device_to_world = Mat3::from_quat(turn) * bone * mounting;
    let felt = device_to_world.transpose() * (Mat3::from_quat(turn) * acceleration + Vec3::Y * GRAVITY);
    let device_to_earth = earth_to_world().inverse() * Quat::from_mat3(&device_to_world);
    (felt.to_array(), device_to_earth.normalize().to_array())
}

/// Pushes `window` at about 100 Hz with jittered timestamps from `start_ms`, interpolating the
/// 20 fps signals, and steps the session every 50 samples; returns everything given out.
fn stream<'a>(session: &mut CaptureSession, models: impl Into<SessionModels<'a>>, window: &ImuWindow, wearing: Wearing, start_ms: f64) -> Vec<SessionOutput> {
    stream_shaken(session, models, window, wearing, start_ms, |_| Vec3::ZERO)
}

/// [`stream`], each sample's acceleration (in the body's world) plus `shake` of its time in ms.
fn stream_shaken<'a>(session: &mut CaptureSession, models: impl Into<SessionModels<'a>>, window: &ImuWindow, wearing: Wearing, start_ms: f64, shake: impl Fn(f64) -> Vec3) -> Vec<SessionOutput> {
    let models = models.into();
    let duration_ms = (window.frames - 1) as f64 * 50.0;
    let mut outputs = Vec::new();
    let mut sample = 0;
    loop {
        let jitter = [0.0, 2.5, -1.5, 3.0, -2.0][sample % 5];
        let t = sample as f64 * 10.0 + jitter;
        if t > duration_ms {
            break;
        }
        let position = (t / 50.0).max(0.0);
        let (frame, fraction) = (position.floor() as usize, (position.fract()) as f32);
        let next = (frame + 1).min(window.frames - 1);
        for slot in window.slots() {
            let signal = window.signals[slot].as_ref().unwrap();
            let acceleration = signal.acceleration[frame].lerp(signal.acceleration[next], fraction) + shake(t);
            let (a, b) = (Quat::from_mat3(&signal.orientation[frame]), Quat::from_mat3(&signal.orientation[next]));
            let bone = Mat3::from_quat(a.slerp(b, fraction));
            let (felt, quaternion) = device_sample(bone, acceleration, wearing.mounting[slot.index()], wearing.turn);
            session.push(slot, start_ms + t.max(0.0), &felt, &quaternion).unwrap();
        }
        sample += 1;
        if sample % 50 == 0 {
            outputs.push(session.step(models).unwrap());
        }
    }
    outputs.push(session.finish(models).unwrap());
    outputs
}

fn joints_of(outputs: &[SessionOutput]) -> Vec<Vec3> {
    let mut joints = Vec::new();
    for output in outputs {
        assert_eq!(output.first_frame * 22, joints.len(), "frames are given out in order, none twice");
        joints.extend_from_slice(&output.joints);
    }
    joints
}

fn phone_session(slots: &str) -> CaptureSession {
    CaptureSession::new(slots, PerSlot::filled(phone_format()), SessionOptions::default()).unwrap()
}

/// Mean distance between root-relative poses, metres.
fn pose_difference(a: &[Vec3], b: &[Vec3]) -> f32 {
    let frames = a.len().min(b.len()) / 22;
    let mut total = 0.0;
    for f in 0..frames {
        for j in 0..22 {
            total += ((a[f * 22 + j] - a[f * 22]) - (b[f * 22 + j] - b[f * 22])).length();
        }
    }
    total / (frames * 22) as f32
}

#[wasm_bindgen_test(unsupported = test)]
fn a_device_stream_gives_the_captured_motion_continuously() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let window = long_window();
    let mut session = phone_session(&window.slots().iter().map(|s| s.code()).collect::<Vec<_>>().join("+"));
    let outputs = stream(&mut session, &pipeline, &window, PLAIN, 1_700_000_000_000.0);
    let joints = joints_of(&outputs);
    let status = session.status();
    assert_eq!(joints.len(), status.frames_resampled * 22, "every resampled frame is given out");
    assert!(status.frames_resampled >= 185, "{} frames", status.frames_resampled);
    // A window every 16 frames, and one more over the recording's last frames.
    assert_eq!(status.windows, 2 + (status.frames_resampled - 64) / 16);
    assert!(status.rate_hz[0] > 90.0 && status.rate_hz[0] < 110.0, "{:?}", status.rate_hz);

    // The first window's frames are what the model captures from the same window directly.
    let direct = pipeline.model.capture(&[window_prefix(&window)]).unwrap().remove(0).joints;
    let difference = pose_difference(&joints[..32 * 22], &direct.positions()[..32 * 22]);
    assert!(difference < 0.03, "session and direct capture differ by {difference} m on average");

    // Continuous: no frame-to-frame jump of the root or of a pose beyond walking pace.
    for f in 1..joints.len() / 22 {
        let step = (joints[f * 22] - joints[(f - 1) * 22]).length();
        assert!(step < 0.2, "the root jumps {step} m at frame {f}");
        let change = pose_difference(&joints[f * 22..(f + 1) * 22], &joints[(f - 1) * 22..f * 22]);
        assert!(change < 0.1, "the pose jumps {change} m at frame {f}");
    }
}

fn window_prefix(window: &ImuWindow) -> ImuWindow {
    first_frames(window, 64)
}

fn first_frames(window: &ImuWindow, frames: usize) -> ImuWindow {
    let mut prefix = window.clone();
    prefix.frames = frames;
    for signal in prefix.signals.values_mut().flatten() {
        signal.acceleration.truncate(frames);
        signal.orientation.truncate(frames);
    }
    prefix
}

#[wasm_bindgen_test(unsupported = test)]
fn a_recording_shorter_than_a_window_still_gives_its_motion() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let (_, window) = reference();
    // Two seconds: 40 frames at 20 fps, under the 64 of a window.
    let short = first_frames(&window, 40);
    let mut session = phone_session(&short.slots().iter().map(|s| s.code()).collect::<Vec<_>>().join("+"));
    let outputs = stream(&mut session, &pipeline, &short, PLAIN, 1_700_000_000_000.0);
    let joints = joints_of(&outputs);
    let status = session.status();
    assert!(status.frames_resampled >= 38, "{} frames", status.frames_resampled);
    assert_eq!(joints.len(), status.frames_resampled * 22, "every recorded frame is given out");
    assert_eq!(status.windows, 1);
    assert!(joints.iter().all(|p| p.is_finite()));
    // The window's model input, as training on real streams reads it: its recorded frames only.
    let inputs: Vec<_> = outputs.iter().flat_map(|o| &o.inputs).collect();
    assert_eq!((inputs.len(), inputs[0].start, inputs[0].frames), (1, 0, status.frames_resampled));
    // The same motion as the full window's capture over its first second.
    let direct = pipeline.model.capture(&[window_prefix(&window)]).unwrap().remove(0).joints;
    let difference = pose_difference(&joints[..20 * 22], &direct.positions()[..20 * 22]);
    assert!(difference < 0.05, "the short recording's poses differ by {difference} m on average");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_devices_vibration_does_not_reach_the_model_as_motion() {
    // A real accelerometer at 100 Hz also reads what a 20 fps frame cannot hold (a 25 Hz
    // tremor, footfalls): read at the frame times it aliases into a 5 Hz swing the virtual IMUs,
    // smoothed over 5 frames, never had. The session averages each frame's span and smooths as
    // the virtual IMUs do, so the shaken stream gives the model nearly the clean one's input.
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let (_, window) = reference();
    let slots = window.slots().iter().map(|s| s.code()).collect::<Vec<_>>().join("+");
    let input_of = |shake: &dyn Fn(f64) -> Vec3| {
        let mut session = phone_session(&slots);
        let outputs = stream_shaken(&mut session, &pipeline, &window, PLAIN, 1_700_000_000_000.0, shake);
        outputs.iter().flat_map(|o| o.inputs.clone()).next().expect("a window").window
    };
    let clean = input_of(&|_| Vec3::ZERO);
    let shaken = input_of(&|t| Vec3::new(4.0, 2.0, -3.0) * (t * 0.025 * std::f64::consts::TAU).sin() as f32);
    let mut total = 0.0;
    let mut count = 0;
    for (a, b) in clean.signals.values().flatten().zip(shaken.signals.values().flatten()) {
        for (x, y) in a.acceleration.iter().zip(&b.acceleration) {
            total += (*x - *y).length();
            count += 1;
        }
    }
    let mean = total / count as f32;
    assert!(mean < 0.5, "a 5.4 m/s^2 tremor moves the model's input by {mean:.2} m/s^2 on average");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_forearm_raised_through_the_orientation_filter_rises_in_the_models_input() {
    // A watch's raw accelerometer and gyroscope through OrientationFilter into the session, as a
    // page without an orientation channel feeds them (UTD-MHAD's wrist, sp-sw-har's watch): the
    // forearm hangs for a second (calibration), then rises forward to horizontal and back, twice.
    // Its angle from vertical in the model's input must follow the truth.
    use ego4o::motion::representation::rotation_between;
    use ego4o::motion::skeleton::rest_direction;
    use ego4o::sensors::orientation_filter::OrientationFilter;
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let slot = Slot::RightWrist;
    let rest = rest_direction(slot.bone().1);
    // Forearm direction at time t (s): down, then forward and up to horizontal, 2 s a cycle.
    let raise = |t: f64| if t < 1.0 { 0.0 } else { (std::f64::consts::PI / 4.0) * (1.0 - ((t - 1.0) * std::f64::consts::PI).cos()) } as f32;
    let direction = |t: f64| Vec3::new(0.0, -raise(t).cos(), raise(t).sin());
    // A watch strapped at an angle to the forearm.
    let mounting = Mat3::from_rotation_x(0.4) * Mat3::from_rotation_z(-0.3);
    let device = |t: f64| Mat3::from_quat(rotation_between(rest, direction(t))) * mounting;
    let format = StreamFormat { includes_gravity: true, orientation: OrientationFormat::QuaternionXyzw, ..StreamFormat::default() };
    let mut session = CaptureSession::new("RW", PerSlot::filled(format), SessionOptions::default()).unwrap();
    let mut filter = OrientationFilter::default();
    let (start_ms, dt) = (1_700_000_000_000.0, 0.01);
    let mut outputs = Vec::new();
    for i in 0..500 {
        let t = i as f64 * dt;
        let (felt, rate) = raw_sample(&device, t, dt);
        let quaternion = filter.update(start_ms + t * 1000.0, felt, rate).unwrap();
        session.push(slot, start_ms + t * 1000.0, &felt.to_array(), &quaternion.to_array()).unwrap();
        if i == 90 {
            session.calibrate(Pose::Standing, 0.8, None).unwrap();
        }
        if i > 90 && i % 50 == 0 {
            outputs.push(session.step(&pipeline).unwrap());
        }
    }
    outputs.push(session.finish(&pipeline).unwrap());
    let elevation = |d: Vec3| d.normalize().y.clamp(-1.0, 1.0).acos().to_degrees();
    let mut errors = Vec::new();
    for input in outputs.iter().flat_map(|o| &o.inputs) {
        let signal = input.window.signals[slot].as_ref().unwrap();
        for (k, bone) in signal.orientation.iter().enumerate().take(input.frames) {
            // Frames count from the calibration (the newest sample then).
            let t = 0.9 + (input.start + k) as f64 * 0.05;
            errors.push((elevation(*bone * rest) - elevation(direction(t))).abs());
        }
    }
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    let worst = errors.iter().copied().fold(0.0, f32::max);
    assert!(!errors.is_empty());
    assert!(mean < 5.0 && worst < 15.0, "the input's forearm elevation is off by {mean:.1} degrees on average ({worst:.1} at worst)");
}

/// What a device without an orientation channel reads at time `t` (s) of its motion `device(t)`
/// (device-to-world), sampled every `dt`: the accelerometer's gravity felt in the device frame
/// (the motion is slow: nothing more) and the gyroscope's device-frame rate to the next sample.
fn raw_sample(device: &impl Fn(f64) -> Mat3, t: f64, dt: f64) -> (Vec3, Vec3) {
    let (now, next) = (device(t), device(t + dt));
    let step = Quat::from_mat3(&(now.transpose() * next));
    (now.transpose() * Vec3::Y * GRAVITY, step.to_scaled_axis() / dt as f32)
}

/// Two devices' motions `devices[k](t)` (device-to-world, t in s) through an OrientationFilter
/// each, at 100 Hz for `seconds`, calibrated in `pose` at 1.1 s over the 0.8 s before; everything
/// the session gave out.
fn filtered(slots: [Slot; 2], devices: [&dyn Fn(f64) -> Mat3; 2], pose: Pose, seconds: f64) -> Vec<SessionOutput> {
    use ego4o::sensors::orientation_filter::OrientationFilter;
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let codes: Vec<&str> = slots.iter().map(|s| s.code()).collect();
    let mut session = CaptureSession::new(&codes.join("+"), PerSlot::filled(phone_format()), SessionOptions::default()).unwrap();
    let mut filters = [OrientationFilter::default(), OrientationFilter::default()];
    let (start_ms, dt) = (1_700_000_000_000.0, 0.01);
    let mut outputs = Vec::new();
    for i in 0..(seconds / dt).round() as usize {
        let t = i as f64 * dt;
        for (k, slot) in slots.iter().enumerate() {
            let (felt, rate) = raw_sample(&devices[k], t, dt);
            let quaternion = filters[k].update(start_ms + t * 1000.0, felt, rate).unwrap();
            session.push(*slot, start_ms + t * 1000.0, &felt.to_array(), &quaternion.to_array()).unwrap();
        }
        if i == 110 {
            session.calibrate(pose, 0.8, None).unwrap();
        }
        if i > 110 && i % 50 == 0 {
            outputs.push(session.step(&pipeline).unwrap());
        }
    }
    outputs.push(session.finish(&pipeline).unwrap());
    outputs
}

/// [`filtered`] for 4.5 s, the bones moving from 1.2 s to 2.2 s: each slot's mean angle from
/// hanging (degrees) in the model's input from 2.4 s on, and how many frames that is.
fn hanging_after_moving(slots: [Slot; 2], devices: [&dyn Fn(f64) -> Mat3; 2], pose: Pose) -> [(f32, usize); 2] {
    use ego4o::motion::skeleton::rest_direction;
    let outputs = filtered(slots, devices, pose, 4.5);
    slots.map(|slot| {
        let rest = rest_direction(slot.bone().1);
        let mut angles = Vec::new();
        for input in outputs.iter().flat_map(|o| &o.inputs) {
            let signal = input.window.signals[slot].as_ref().unwrap();
            // Frames count from the calibration (the newest sample then, 1.1 s).
            for (k, bone) in signal.orientation.iter().enumerate().take(input.frames) {
                if 1.1 + (input.start + k) as f64 * 0.05 > 2.4 {
                    angles.push((*bone * rest).angle_between(Vec3::NEG_Y).to_degrees());
                }
            }
        }
        (angles.iter().sum::<f32>() / angles.len().max(1) as f32, angles.len())
    })
}

/// Eases from 1 (at 1.2 s) to 0 (at 2.2 s).
fn lowering(t: f64) -> f32 {
    (0.5 * (1.0 + ((t - 1.2).clamp(0.0, 1.0) * std::f64::consts::PI).cos())) as f32
}

#[wasm_bindgen_test(unsupported = test)]
fn a_seated_calibration_reads_each_device_in_its_own_heading() {
    // sp-sw-har's devices as a page feeds them: a phone in the right pocket (on the thigh's
    // side, rolled 40 degrees about its long axis) and a watch on the left wrist, each through
    // its own OrientationFilter, so each has a heading of its own. Seated (hands on the
    // thighs, the thigh sloping to the knee as the seated calibration takes it), calibrated
    // seated, then the person stands up and stands, arms hanging: the thigh and the forearm
    // must hang in the model's input. Before, one heading (from the phone's screen) was taken
    // for both, and a pocket's screen on a seated thigh faces sideways: the thigh stayed up
    // while the person stood.
    use ego4o::motion::representation::rotation_between;
    use ego4o::motion::skeleton::rest_direction;
    use ego4o::sensors::mounting::Mounting;
    let slots = [Slot::RightHip, Slot::LeftWrist];
    let seated = [ego4o::capture::session::SEATED_THIGH_FROM_HANGING_DEG.to_radians(), std::f32::consts::FRAC_PI_2];
    let worn = [Mounting::TopUpScreenOut.device_in_bone(slots[0]) * Mat3::from_rotation_y(40f32.to_radians()), Mounting::Watch.device_in_bone(slots[1]) * Mat3::from_rotation_x(0.2)];
    let device = |k: usize| {
        let rest = rest_direction(slots[k].bone().1);
        move |t: f64| {
            let lift = seated[k] * lowering(t);
            Mat3::from_quat(rotation_between(rest, Vec3::new(0.0, -lift.cos(), lift.sin()))) * worn[k]
        }
    };
    let (thigh, forearm) = (device(0), device(1));
    for (slot, (mean, frames)) in slots.iter().zip(hanging_after_moving(slots, [&thigh, &forearm], Pose::Seated)) {
        assert!(frames > 20 && mean < 10.0, "standing, the {slot:?} bone reads {mean:.0} degrees from hanging in the model's input");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn a_body_that_turns_round_and_sits_down_sits() {
    // sp-sw-har's ending: seated and calibrated, the person stands up (1.2-2.2 s), turns round
    // (2.6-3.6 s) and sits down again (3.8-4.8 s), a pocketed phone and a watch each through its
    // own OrientationFilter. Every window that holds the sitting down began before the turn, so
    // cut facing the way the body faced then, its seated thigh pointed backwards in the model's
    // input, and the body stood (the phone and watch of sp-sw-har's last seated segments: the
    // thigh 117 degrees off the window's forward, the captured one 49 from hanging against 80).
    use ego4o::motion::representation::rotation_between;
    use ego4o::motion::skeleton::rest_direction;
    use ego4o::sensors::mounting::Mounting;
    let slots = [Slot::RightHip, Slot::LeftWrist];
    let seated = [ego4o::capture::session::SEATED_THIGH_FROM_HANGING_DEG.to_radians(), std::f32::consts::FRAC_PI_2];
    let worn = [Mounting::TopUpScreenOut.device_in_bone(slots[0]), Mounting::Watch.device_in_bone(slots[1])];
    let ease = |t: f64| (0.5 * (1.0 - (t.clamp(0.0, 1.0) * std::f64::consts::PI).cos())) as f32;
    let device = |k: usize| {
        let rest = rest_direction(slots[k].bone().1);
        move |t: f64| {
            let lift = seated[k] * (1.0 - ease(t - 1.2) + ease(t - 3.8));
            let turn = Mat3::from_rotation_y(std::f32::consts::PI * ease(t - 2.6));
            turn * Mat3::from_quat(rotation_between(rest, Vec3::new(0.0, -lift.cos(), lift.sin()))) * worn[k]
        }
    };
    let (thigh, forearm) = (device(0), device(1));
    let outputs = filtered(slots, [&thigh, &forearm], Pose::Seated, 8.0);
    // Frames count from the calibration (the newest sample then, 1.1 s); seated again from 4.8 s.
    let seated_again = |frame: usize| 1.1 + frame as f64 * 0.05 > 5.5;
    let thigh_rest = rest_direction(slots[0].bone().1);
    for input in outputs.iter().flat_map(|o| &o.inputs) {
        let signal = input.window.signals[Slot::RightHip].as_ref().unwrap();
        for (k, bone) in signal.orientation.iter().enumerate().take(input.frames).filter(|(k, _)| seated_again(input.start + k)) {
            let thigh = *bone * thigh_rest;
            let off_forward = (thigh * Vec3::new(1.0, 0.0, 1.0)).angle_between(Vec3::Z).to_degrees();
            assert!(off_forward < 30.0, "frame {}: the seated thigh points {off_forward:.0} degrees off the window's forward", input.start + k);
        }
    }
    let joints = joints_of(&outputs);
    let thighs: Vec<f32> = (0..joints.len() / 22).filter(|&f| seated_again(f)).map(|f| (joints[f * 22 + 5] - joints[f * 22 + 2]).angle_between(Vec3::NEG_Y).to_degrees()).collect();
    assert!(thighs.len() > 40, "{} seated frames given out", thighs.len());
    let mean = thighs.iter().sum::<f32>() / thighs.len() as f32;
    assert!(mean > 50.0, "seated again, the captured thigh is {mean:.0} degrees from hanging");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_phone_calibrated_seated_in_a_pocket_walks_level() {
    // A pocket folds a seated hip's phone back: here by 30 degrees, so calibrated seated (taken
    // at the usual seated slope) the phone reads every upright thigh 30 degrees too far forward,
    // a crouch (sp-sw-har's walking phones read 28 degrees forward on average in the model's
    // input before the session levelled them: reports/real.md at 2d553fe).
    // The person stands up (1.2-2.2 s) and walks from 2.4 s, the thigh swinging 15 degrees either
    // side of a walking thigh's mean pitch; by 7 s the input's thigh must swing about that mean.
    use ego4o::capture::session::{GAIT_THIGH_PITCH_DEG, SEATED_THIGH_FROM_HANGING_DEG, pitch_forward_deg};
    use ego4o::motion::representation::rotation_between;
    use ego4o::motion::skeleton::rest_direction;
    use ego4o::sensors::mounting::Mounting;
    let slots = [Slot::RightHip, Slot::LeftWrist];
    let worn = [Mounting::TopUpScreenOut.device_in_bone(slots[0]), Mounting::Watch.device_in_bone(slots[1])];
    let ease = |t: f64| (0.5 * (1.0 - (t.clamp(0.0, 1.0) * std::f64::consts::PI).cos())) as f32;
    let along = |slot: Slot, pitch_deg: f32| {
        let pitch = pitch_deg.to_radians();
        Mat3::from_quat(rotation_between(rest_direction(slot.bone().1), Vec3::new(0.0, -pitch.cos(), pitch.sin())))
    };
    let thigh = |t: f64| {
        let stride = if t > 2.4 { 15.0 * (2.0 * std::f64::consts::PI * 0.9 * (t - 2.4)).sin() as f32 } else { 0.0 };
        let pitch = SEATED_THIGH_FROM_HANGING_DEG + (GAIT_THIGH_PITCH_DEG - SEATED_THIGH_FROM_HANGING_DEG) * ease(t - 1.2) + stride;
        let pocket_tilt = 30.0 * (1.0 - ease(t - 1.2));
        along(slots[0], pitch - pocket_tilt) * worn[0]
    };
    let forearm = |t: f64| along(slots[1], 90.0 * (1.0 - ease(t - 1.2))) * worn[1];
    let outputs = filtered(slots, [&thigh, &forearm], Pose::Seated, 10.0);
    // Frames count from the calibration (the newest sample then, 1.1 s).
    let rest = rest_direction(slots[0].bone().1);
    let pitches: Vec<f32> = outputs
        .iter()
        .flat_map(|o| &o.inputs)
        .flat_map(|input| {
            let signal = input.window.signals[Slot::RightHip].as_ref().unwrap();
            signal.orientation.iter().take(input.frames).enumerate().filter(move |(k, _)| 1.1 + (input.start + k) as f64 * 0.05 > 7.0).map(|(_, bone)| pitch_forward_deg(*bone * rest, Vec3::Z))
        })
        .collect();
    assert!(pitches.len() > 40, "{} walking frames in the input", pitches.len());
    let mean = pitches.iter().sum::<f32>() / pitches.len() as f32;
    assert!((mean - GAIT_THIGH_PITCH_DEG).abs() < 5.0, "walking, the input's thigh swings about {mean:.0} degrees forward, not {GAIT_THIGH_PITCH_DEG}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_t_pose_calibration_reads_the_arms_out_to_the_sides() {
    // A watch on each wrist through its own OrientationFilter: arms out to the sides
    // (calibrated in the T-pose), then lowered to hanging. The forearms must hang in the
    // model's input; before, the T-pose was read as arms hanging, so lowered arms read as
    // raised by 90 degrees.
    use ego4o::motion::representation::rotation_between;
    use ego4o::motion::skeleton::rest_direction;
    use ego4o::sensors::mounting::Mounting;
    let slots = [Slot::LeftWrist, Slot::RightWrist];
    let device = |slot: Slot, side: f32| {
        let (rest, mounting) = (rest_direction(slot.bone().1), Mounting::Watch.device_in_bone(slot));
        move |t: f64| {
            let out = std::f32::consts::FRAC_PI_2 * lowering(t);
            Mat3::from_quat(rotation_between(rest, Vec3::new(side * out.sin(), -out.cos(), 0.0))) * mounting
        }
    };
    let (left, right) = (device(slots[0], 1.0), device(slots[1], -1.0));
    for (slot, (mean, frames)) in slots.iter().zip(hanging_after_moving(slots, [&left, &right], Pose::TPose)) {
        assert!(frames > 20 && mean < 10.0, "lowered, the {slot:?} forearm reads {mean:.0} degrees from hanging in the model's input");
    }
}

/// Two seconds standing still, arms hanging, as the devices of `wearing` report it.
fn stand(session: &mut CaptureSession, slots: &[Slot], wearing: Wearing, start_ms: f64) {
    for i in 0..200 {
        for &slot in slots {
            let child = slot.bone().1;
            let bone = match slot {
                Slot::LeftWrist | Slot::RightWrist => {
                    Mat3::from_quat(ego4o::motion::representation::rotation_between(ego4o::motion::skeleton::rest_direction(child), Vec3::NEG_Y))
                }
                _ => Mat3::IDENTITY,
            };
            let (felt, quaternion) = device_sample(bone, Vec3::ZERO, wearing.mounting[slot.index()], wearing.turn);
            session.push(slot, start_ms + i as f64 * 10.0, &felt, &quaternion).unwrap();
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn a_motionless_calibrated_device_keeps_the_body_in_place() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    for pose in [Pose::Standing, Pose::Seated, Pose::TPose] {
        for slots in [[Slot::LeftWrist].as_slice(), &[Slot::RightHip], &[Slot::LeftWrist, Slot::RightHip]] {
            let name = format!("{} calibrated {pose:?}", slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+"));
            let mut session = phone_session(&slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+"));
            stand(&mut session, slots, PLAIN, 0.0);
            session.calibrate(pose, 1.0, Some(180.0)).unwrap();
            let mut outputs = Vec::new();
            // Ten seconds more of the same stillness.
            for second in 0..5 {
                stand(&mut session, slots, PLAIN, 2000.0 + 2000.0 * second as f64);
                outputs.push(session.step(&pipeline).unwrap());
            }
            outputs.push(session.finish(&pipeline).unwrap());
            let joints = joints_of(&outputs);
            let frames = joints.len() / 22;
            assert!(frames >= 190, "{name}: {frames} frames");
            // Every joint, not only the pelvis: windows cut at different frames each fit the
            // still input with a slightly different pose, and their blend once bobbed the body.
            let seconds = (frames - 1) as f32 / 20.0;
            for joint in 0..22 {
                let path: f32 = (1..frames).map(|f| (joints[f * 22 + joint] - joints[(f - 1) * 22 + joint]).length()).sum();
                let speed = path / seconds;
                assert!(speed < 0.02, "{name}: joint {joint} moves at {speed:.3} m/s while every device is still");
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn a_wrist_alone_twisting_does_not_turn_the_body() {
    use ego4o::motion::representation::{hips_facing, rotation_between};
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    for slot in [Slot::LeftWrist, Slot::RightWrist] {
        let mut session = phone_session(slot.code());
        stand(&mut session, &[slot], PLAIN, 0.0);
        session.calibrate(Pose::Standing, 1.0, None).unwrap();
        let hanging = Mat3::from_quat(rotation_between(ego4o::motion::skeleton::rest_direction(slot.bone().1), Vec3::NEG_Y));
        // Ten seconds of the forearm hanging and twisting 80 degrees either way at 0.5 Hz, as a
        // hand turning a key: nothing a wrist does tells which way the body faces.
        let mut outputs = Vec::new();
        for i in 0..1000 {
            let time_ms = 2000.0 + i as f64 * 10.0;
            let twist = 80f32.to_radians() * (std::f32::consts::PI * time_ms as f32 / 1000.0).sin();
            let (felt, quaternion) = device_sample(Mat3::from_rotation_y(twist) * hanging, Vec3::ZERO, Mat3::IDENTITY, Quat::IDENTITY);
            session.push(slot, time_ms, &felt, &quaternion).unwrap();
            if i % 50 == 49 {
                outputs.push(session.step(&pipeline).unwrap());
            }
        }
        outputs.push(session.finish(&pipeline).unwrap());
        let joints = joints_of(&outputs);
        let worst = joints.chunks_exact(22).filter_map(hips_facing).map(|f| f.x.atan2(f.z).to_degrees().abs()).fold(0.0f32, f32::max);
        assert!(worst < 20.0, "{}: the body turns {worst:.0} degrees with the forearm's twist", slot.code());
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn calibration_undoes_the_mounting_and_the_compass_heading() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let window = long_window();
    let slots = window.slots();
    let name = slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+");
    let facing_deg = 30.0f32;
    let direction = Vec3::new(facing_deg.to_radians().sin(), 0.0, -facing_deg.to_radians().cos());
    let worn = Wearing {
        mounting: std::array::from_fn(|i| Mat3::from_axis_angle(Vec3::new(1.0, 0.5, i as f32).normalize(), (40.0 + 10.0 * i as f32).to_radians())),
        turn: Quat::from_rotation_y(direction.x.atan2(direction.z)),
    };
    let run = |wearing: Wearing, facing: f32| {
        let mut session = phone_session(&name);
        stand(&mut session, &slots, wearing, 0.0);
        session.calibrate(Pose::Standing, 1.0, Some(facing)).unwrap();
        joints_of(&stream(&mut session, &pipeline, &window, wearing, 2000.0))
    };
    // Plain devices with the body facing the world's +Z (south, heading 180) against mounted
    // devices on a body facing 30 degrees.
    let (plain, rotated) = (run(PLAIN, 180.0), run(worn, facing_deg));
    assert_eq!(plain.len(), rotated.len());
    let distances: Vec<f32> = plain.iter().zip(&rotated).map(|(a, b)| (*a - *b).length()).collect();
    let worst = distances.iter().fold(0.0f32, |a, &b| a.max(b));
    let mean = distances.iter().sum::<f32>() / distances.len() as f32;
    // The same motion up to float rounding through the rotations (and the model after them).
    assert!(mean < 2e-3 && worst < 3e-2, "calibrated capture differs by {mean} m on average, {worst} m at worst");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_calibration_found_at_a_recordings_end_calibrates_it_from_its_start() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let window = long_window();
    let slots = window.slots();
    let name = slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+");
    let worn = Wearing {
        mounting: std::array::from_fn(|i| Mat3::from_axis_angle(Vec3::new(0.5, 1.0, i as f32).normalize(), (35.0 + 10.0 * i as f32).to_radians())),
        turn: Quat::from_rotation_y(0.7),
    };
    // Calibrated where the person stands still before the motion, as a page asks...
    let mut opening = phone_session(&name);
    stand(&mut opening, &slots, worn, 0.0);
    opening.calibrate(Pose::Standing, 1.0, None).unwrap();
    let expected = joints_of(&stream(&mut opening, &pipeline, &window, worn, 2000.0));
    // ...and by a recording that stands still the same way only after it.
    let mut recording = phone_session(&name);
    assert!(recording.calibration().is_none(), "nothing to carry before a calibration");
    let end_ms = 2000.0 + (window.frames as f64) * 50.0;
    stream(&mut recording, &pipeline, &window, worn, 0.0);
    stand(&mut recording, &slots, worn, end_ms);
    recording.calibrate(Pose::Standing, 1.0, None).unwrap();
    let found = recording.calibration().unwrap();
    assert_eq!(found.pose(), Pose::Standing);
    let mut replayed = phone_session(&name);
    stand(&mut replayed, &slots, worn, 0.0);
    replayed.restore_calibration(&found).unwrap();
    assert!(replayed.status().calibrated);
    let restored = joints_of(&stream(&mut replayed, &pipeline, &window, worn, 2000.0));
    assert_eq!(expected.len(), restored.len());
    let worst = expected.iter().zip(&restored).map(|(a, b)| (*a - *b).length()).fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "the carried calibration captures {worst} m from the one taken in place");
    // Restored before any sample, the motion starts at the first (the last sample falls a few ms
    // short of the window's last frame).
    let mut fresh = phone_session(&name);
    fresh.restore_calibration(&found).unwrap();
    let frames = joints_of(&stream(&mut fresh, &pipeline, &window, worn, 2000.0)).len() / 22;
    assert!(frames + 1 >= window.frames, "{frames} frames of a {}-frame recording", window.frames);
    let mut other = phone_session(if name == "LW" { "RW" } else { "LW" });
    let error = other.restore_calibration(&found).unwrap_err().to_string();
    assert!(error.contains(&name), "{error}");
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_samples_get_clear_errors_and_lose_nothing() {
    let mut session = phone_session("LP+LW");
    let sample = ([0.0, 0.0, GRAVITY], [0.0, 0.0, 0.0, 1.0]);
    session.push(Slot::LeftHip, 100.0, &sample.0, &sample.1).unwrap();
    let error = |result: ego4o::Result<()>| result.unwrap_err().to_string();

    assert!(error(session.push(Slot::LeftHip, 90.0, &sample.0, &sample.1)).contains("before the previous"));
    assert!(error(session.push(Slot::LeftHip, 110.0, &[f32::NAN, 0.0, 0.0], &sample.1)).contains("NaN"));
    assert!(error(session.push(Slot::RightWrist, 110.0, &sample.0, &sample.1)).contains("slot RW is not worn"));
    assert!(error(session.push(Slot::LeftHip, 110.0, &sample.0[..2], &sample.1)).contains("3 values"));
    assert!(error(session.push(Slot::LeftHip, 110.0, &sample.0, &sample.1[..3])).contains("4 values"));
    // None of the refused samples was kept: the next good one still follows the first.
    session.push(Slot::LeftHip, 110.0, &sample.0, &sample.1).unwrap();
    assert_eq!(session.status().samples, vec![2, 0]);

    assert!(CaptureSession::new("", PerSlot::filled(StreamFormat::default()), SessionOptions::default()).is_err());
    assert!(CaptureSession::new("LP+LK", PerSlot::filled(StreamFormat::default()), SessionOptions::default()).unwrap_err().to_string().contains("unknown sensor slot 'LK'"));
    // Options as a page writes them: misspelt names and values are refused, not ignored.
    let config = SessionConfig::from_json(r#"{"slots": "LP+LW", "format": {"includesGravity": true}, "formats": {"LW": {"accelerationUnit": "g"}}, "optimise": {"iterations": 5}}"#).unwrap();
    assert_eq!(config.start().unwrap().slots(), &[Slot::LeftHip, Slot::LeftWrist]);
    assert!(SessionConfig::from_json(r#"{"slots": "LP", "hopFrame": 8}"#).unwrap_err().to_string().contains("unknown field `hopFrame`"));
    assert!(SessionConfig::from_json(r#"{"slots": "LP", "format": {"unit": "g"}}"#).unwrap_err().to_string().contains("unknown field `unit`"));
    assert!(SessionConfig::from_json(r#"{"slots": "LP", "format": {"accelerationUnit": "G"}}"#).unwrap_err().to_string().contains("unknown variant `G`"));
    let unknown_slot = SessionConfig::from_json(r#"{"slots": "LP", "formats": {"XX": {}}}"#).unwrap().start();
    assert!(unknown_slot.unwrap_err().to_string().contains("unknown sensor slot 'XX'"));
    // How the devices are worn: a preset or two axes at right angles, by slot.
    let worn = SessionConfig::from_json(r#"{"slots": "RP+LW", "mounting": {"RP": "top-down-screen-in", "LW": {"axes": {"down": "+x", "out": "-z"}}}}"#).unwrap();
    assert!(worn.start().is_ok());
    let start_error = |json: &str| SessionConfig::from_json(json).and_then(|config| config.start()).unwrap_err().to_string();
    assert!(start_error(r#"{"slots": "RP", "mounting": {"RP": "sideways"}}"#).contains("unknown variant `sideways`"));
    assert!(start_error(r#"{"slots": "RP", "mounting": {"RP": {"axes": {"down": "+x", "out": "-x"}}}}"#).contains("right angles"));
    assert!(start_error(r#"{"slots": "RP", "mounting": {"RP": {"axes": {"down": "+w", "out": "-x"}}}}"#).contains("unknown variant `+w`"));
    assert!(start_error(r#"{"slots": "RP", "mounting": {"XX": "watch"}}"#).contains("unknown sensor slot 'XX'"));
    let options = SessionOptions { hop_frames: 0, ..SessionOptions::default() };
    assert!(CaptureSession::new("LP", PerSlot::filled(StreamFormat::default()), options).unwrap_err().to_string().contains("hopFrames"));
    let mut options = SessionOptions::default();
    options.mounting[Slot::LeftHip] = ego4o::sensors::mounting::Mounting::Axes { down: ego4o::sensors::mounting::DeviceAxis::PlusX, out: ego4o::sensors::mounting::DeviceAxis::MinusX };
    assert!(CaptureSession::new("LP", PerSlot::filled(StreamFormat::default()), options).unwrap_err().to_string().contains("right angles"));

    // Calibrating with samples in g declared as m/s^2 says so.
    let mut in_g = phone_session("LP");
    for i in 0..100 {
        in_g.push(Slot::LeftHip, i as f64 * 10.0, &[0.0, 0.0, 1.0], &[0.0, 0.0, 0.0, 1.0]).unwrap();
    }
    let message = in_g.calibrate(Pose::Standing, 1.0, None).unwrap_err().to_string();
    assert!(message.contains("unit"), "{message}");
    // Gravity left in while declared removed says so too.
    let mut gravity = CaptureSession::new("LP", PerSlot::filled(StreamFormat { orientation: OrientationFormat::QuaternionXyzw, ..StreamFormat::default() }), SessionOptions::default()).unwrap();
    for i in 0..100 {
        gravity.push(Slot::LeftHip, i as f64 * 10.0, &[0.0, 0.0, GRAVITY], &[0.0, 0.0, 0.0, 1.0]).unwrap();
    }
    let message = gravity.calibrate(Pose::Standing, 1.0, None).unwrap_err().to_string();
    assert!(message.contains("includesGravity true"), "{message}");
    // A device swung during calibration (its acceleration averaging away from rest) is said to
    // have moved, not to be in the wrong unit.
    let mut moved = phone_session("LP");
    for i in 0..100 {
        let swing = 6.0 + 4.0 * (i as f32 * 0.5).sin();
        moved.push(Slot::LeftHip, i as f64 * 10.0, &[swing, 0.0, GRAVITY], &[0.0, 0.0, 0.0, 1.0]).unwrap();
    }
    let message = moved.calibrate(Pose::Standing, 1.0, None).unwrap_err().to_string();
    assert!(message.contains("moved during calibration"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_hole_in_the_stream_counts_once_and_frames_go_on_after_it() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let mut session = phone_session("LW");
    stand(&mut session, &[Slot::LeftWrist], PLAIN, 0.0);
    session.step(&pipeline).unwrap();
    // One second with no samples: about twenty frame times fall in it.
    stand(&mut session, &[Slot::LeftWrist], PLAIN, 3000.0);
    session.step(&pipeline).unwrap();
    session.finish(&pipeline).unwrap();
    let status = session.status();
    assert_eq!(status.gaps, 1, "one hole of 1 s");
    // The samples end at 4.99 s: frames are given out to there, past the hole (2 to 3 s).
    assert!(status.frames_given_out >= 95, "{} frames given out", status.frames_given_out);
}

#[wasm_bindgen_test(unsupported = test)]
fn hostile_timestamps_and_limits_are_refused_and_the_session_goes_on() {
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let mut session = phone_session("LW");
    stand(&mut session, &[Slot::LeftWrist], PLAIN, 0.0);
    session.step(&pipeline).unwrap();
    let still = ([0.0, 0.0, GRAVITY], [0.0, 0.0, 0.0, 1.0]);
    // Found by fuzzing: a sample 1e12 ms ahead made step() walk the gap one frame at a time.
    let jump = session.push(Slot::LeftWrist, 1990.0 + 1e12, &still.0, &still.1).unwrap_err().to_string();
    assert!(jump.contains("more than an hour"), "{jump}");
    // A 50-minute pause is a hole skipped whole: one step, one gap, frames go on after it.
    stand(&mut session, &[Slot::LeftWrist], PLAIN, 3_000_000.0);
    let started = ego4o::clock::now_ms();
    session.step(&pipeline).unwrap();
    session.finish(&pipeline).unwrap();
    let took_ms = ego4o::clock::now_ms() - started;
    assert!(took_ms < 5000.0, "{took_ms} ms");
    let status = session.status();
    assert_eq!(status.gaps, 1);
    // Frame indices count from the first sample: the samples after the pause end at frame 60,039.
    assert!((60_035..=60_040).contains(&status.frames_given_out), "{} frames given out", status.frames_given_out);

    // Found by fuzzing: a first sample at -1e300 ms made frames at one time until memory ran out.
    let mut far = phone_session("LP");
    let message = far.push(Slot::LeftHip, -1e300, &still.0, &still.1).unwrap_err().to_string();
    assert!(message.contains("not a time in milliseconds"), "{message}");

    // maxGapMs that would bridge hours, or is not a number, is refused.
    for max_gap_ms in [1e300, f64::NAN, 0.0] {
        let options = SessionOptions { max_gap_ms, ..SessionOptions::default() };
        let message = CaptureSession::new("LP", PerSlot::filled(StreamFormat::default()), options).unwrap_err().to_string();
        assert!(message.contains("maxGapMs"), "{message}");
    }
    // Pushes without step() are refused past a bound, not buffered until memory runs out.
    let mut unstepped = phone_session("LP");
    let refused = (0..40_000).find_map(|i| unstepped.push(Slot::LeftHip, i as f64, &still.0, &still.1).err());
    assert!(refused.is_some_and(|e| e.to_string().contains("call step()")));
}

#[wasm_bindgen_test(unsupported = test)]
fn a_description_reaches_the_windows_captured_after_it() {
    let window = long_window();
    let slots = window.slots().iter().map(|s| s.code()).collect::<Vec<_>>().join("+");
    let mut session = phone_session(&slots);
    let refused = session.describe(Some(stand_in_feature(1)), DescriptionSource::Given, &Pipeline::new(fresh_model(None, None))).unwrap_err().to_string();
    assert!(refused.contains("reads no text"), "{refused}");

    // A freshly initialised encoder that reads text: this checks the plumbing, not what a
    // description teaches. Bad features are refused; a description changes the motion of the
    // windows after it, and taking it back restores the motion without one.
    let reading = Pipeline::new(fresh_model(Some(384), None));
    assert!(session.describe(Some(vec![0.5; 3]), DescriptionSource::Given, &reading).unwrap_err().to_string().contains("384"));
    let mut broken = stand_in_feature(1);
    broken[0] = f32::NAN;
    assert!(session.describe(Some(broken), DescriptionSource::Given, &reading).unwrap_err().to_string().contains("not finite"));
    let plain = joints_of(&stream(&mut phone_session(&slots), &reading, &window, PLAIN, 0.0));
    // Loud, so that a random projection's effect shows through a random encoder.
    let loud: Vec<f32> = stand_in_feature(1).iter().map(|x| x * 100.0).collect();
    session.describe(Some(loud), DescriptionSource::Given, &reading).unwrap();
    let described = joints_of(&stream(&mut session, &reading, &window, PLAIN, 0.0));
    let moved = pose_difference(&plain, &described);
    assert!(moved > 1e-3, "the description moved the motion by {moved} m only");
    let mut session = phone_session(&slots);
    session.describe(Some(stand_in_feature(1)), DescriptionSource::Given, &reading).unwrap();
    session.describe(None, DescriptionSource::Given, &reading).unwrap();
    let taken_back = joints_of(&stream(&mut session, &reading, &window, PLAIN, 0.0));
    assert!(pose_difference(&plain, &taken_back) < 1e-5);
}

#[wasm_bindgen_test(unsupported = test)]
fn a_generated_description_is_read_by_the_feedback_encoder_and_a_typed_one_by_the_capture_encoder() {
    let window = long_window();
    let slots = window.slots().iter().map(|s| s.code()).collect::<Vec<_>>().join("+");
    // Two encoders that read text and capture differently: the shipped one, and a fresh one as
    // the feedback encoder (the plumbing, not what either learned).
    let capture = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let feedback = Pipeline::new(fresh_model(Some(384), None));
    let models = SessionModels { capture: &capture, feedback: Some(&feedback) };
    let feature = stand_in_feature(2);
    let described = |source, models: SessionModels| {
        let mut session = phone_session(&slots);
        session.describe(Some(feature.clone()), source, models).unwrap();
        joints_of(&stream(&mut session, models, &window, PLAIN, 0.0))
    };
    let by_capture = described(DescriptionSource::Given, (&capture).into());
    let by_feedback = described(DescriptionSource::Given, (&feedback).into());
    assert!(pose_difference(&by_capture, &by_feedback) > 1e-3, "the two encoders must differ for this test to tell them apart");
    assert!(pose_difference(&described(DescriptionSource::Given, models), &by_capture) < 1e-6, "a typed description is the capture encoder's");
    assert!(pose_difference(&described(DescriptionSource::Generated, models), &by_feedback) < 1e-6, "a generated one is the feedback encoder's");
    // Without a feedback encoder the capture encoder reads generated descriptions too, and the
    // IMUs alone are always the capture encoder's.
    assert!(pose_difference(&described(DescriptionSource::Generated, (&capture).into()), &by_capture) < 1e-6);
    let alone = joints_of(&stream(&mut phone_session(&slots), models, &window, PLAIN, 0.0));
    assert!(pose_difference(&alone, &joints_of(&stream(&mut phone_session(&slots), &capture, &window, PLAIN, 0.0))) < 1e-6);
    // A feedback encoder that reads no text refuses a generated description, keeping none.
    let blind = Pipeline::new(fresh_model(None, None));
    let mut session = phone_session(&slots);
    let refused = session.describe(Some(feature.clone()), DescriptionSource::Generated, SessionModels { capture: &capture, feedback: Some(&blind) }).unwrap_err().to_string();
    assert!(refused.contains("reads no text"), "{refused}");
    assert!(pose_difference(&alone, &joints_of(&stream(&mut session, models, &window, PLAIN, 0.0))) < 1e-6);
}

#[wasm_bindgen_test(unsupported = test)]
fn a_camera_frame_reaches_the_windows_captured_after_it() {
    let window = long_window();
    let slots = window.slots().iter().map(|s| s.code()).collect::<Vec<_>>().join("+");
    let mut session = phone_session(&slots);
    let frame = stand_in_frame(5120, 3);
    let refused = session.see(Some(frame.clone()), &Pipeline::new(fresh_model(Some(384), None))).unwrap_err().to_string();
    assert!(refused.contains("reads no images"), "{refused}");

    // A freshly initialised image projection: the plumbing, not what a frame teaches.
    let reading = Pipeline::new(fresh_model(Some(384), Some(5120)));
    assert!(session.see(Some(vec![0.5; 5119]), &reading).unwrap_err().to_string().contains("5120"));
    let plain = joints_of(&stream(&mut phone_session(&slots), &reading, &window, PLAIN, 0.0));
    session.see(Some(frame.clone()), &reading).unwrap();
    let seen = joints_of(&stream(&mut session, &reading, &window, PLAIN, 0.0));
    let moved = pose_difference(&plain, &seen);
    assert!(moved > 1e-4, "the frame moved the motion by {moved} m only");
    // A frame and a description together differ from the frame alone; taking both back restores
    // the motion without them.
    let mut both = phone_session(&slots);
    both.see(Some(frame.clone()), &reading).unwrap();
    both.describe(Some(stand_in_feature(1)), DescriptionSource::Given, &reading).unwrap();
    let seen_and_described = joints_of(&stream(&mut both, &reading, &window, PLAIN, 0.0));
    assert!(pose_difference(&seen, &seen_and_described) > 1e-4);
    let mut taken_back = phone_session(&slots);
    taken_back.see(Some(frame), &reading).unwrap();
    taken_back.see(None, &reading).unwrap();
    assert!(pose_difference(&plain, &joints_of(&stream(&mut taken_back, &reading, &window, PLAIN, 0.0))) < 1e-5);
}
