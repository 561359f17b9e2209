//! Kinematic facts measured from a window of SMPL-22 joints (metres, Y up): whether and how the
//! person travels relative to where they face, how far they turn, what the hands and feet do,
//! whether they crouch or bow. The thresholds are stated here and in the report that uses them;
//! they read the true joints of training windows to make descriptions, and any joints (captured
//! ones too) for the "facts as a prompt" route.

use glam::Vec3;
use serde::Serialize;

use crate::Result;
use crate::motion::JointSequence;
use crate::motion::representation::facing;

const PELVIS: usize = 0;
const LEFT_KNEE: usize = 4;
const RIGHT_KNEE: usize = 5;
const LEFT_ANKLE: usize = 7;
const RIGHT_ANKLE: usize = 8;
const HEAD: usize = 15;
const LEFT_SHOULDER: usize = 16;
const RIGHT_SHOULDER: usize = 17;
const LEFT_WRIST: usize = 20;
const RIGHT_WRIST: usize = 21;

/// Below this mean horizontal speed the person stays in place, m/s.
pub const STILL_BELOW_M_S: f32 = 0.15;
/// From this speed on the person runs (a brisk walk is about 1.8 m/s), m/s.
pub const RUNNING_FROM_M_S: f32 = 2.2;
/// A heading change of at least this is a turn, degrees.
pub const TURN_FROM_DEGREES: f32 = 45.0;
/// A hand above the head for this share of the window is raised.
pub const RAISED_SHARE: f32 = 0.25;
/// A raised hand moving side to side this many times, each by at least `WAVE_SWING_M`, waves.
pub const WAVE_REVERSALS: usize = 3;
pub const WAVE_SWING_M: f32 = 0.08;
/// An ankle this high above the window's floor while the other stays low is a kick, m.
pub const KICK_HEIGHT_M: f32 = 0.35;
/// A wrist this far ahead of its shoulder along the facing is a punch (or a reach), m.
pub const PUNCH_REACH_M: f32 = 0.5;
/// A pelvis this low above the floor is crouching, m (standing, about 0.9).
pub const CROUCH_BELOW_M: f32 = 0.6;
/// A head this far ahead of the pelvis along the facing is a bow, m.
pub const BOW_AHEAD_M: f32 = 0.25;

/// How the person travels over the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Travel {
    InPlace,
    Walking,
    Running,
}

/// Where the travel goes relative to the facing at the window's start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    Forward,
    Backward,
    Left,
    Right,
}

/// Which hand (or both).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Hands {
    Left,
    Right,
    Both,
}

/// What a window's motion shows.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MotionFacts {
    pub speed_m_s: f32,
    pub travel: Travel,
    /// `None` when in place.
    pub direction: Option<Direction>,
    /// Heading change from the first frame to the last, degrees, positive to the left
    /// (anticlockwise seen from above).
    pub turn_degrees: f32,
    pub raised: Option<Hands>,
    pub waving: Option<Hands>,
    pub kick: bool,
    pub punch: bool,
    pub crouch: bool,
    pub bow: bool,
}

impl MotionFacts {
    /// The facts as plain text for a language model's prompt (the facts-as-prompt route, which
    /// any external model can take): "travels: walking at 1.3 m/s, forward; turns: 90 degrees
    /// left; hands raised: none; ...".
    pub fn as_prompt(&self) -> String {
        let hands = |h: Option<Hands>| match h {
            None => "none",
            Some(Hands::Left) => "left",
            Some(Hands::Right) => "right",
            Some(Hands::Both) => "both",
        };
        let travel = match self.travel {
            Travel::InPlace => "stays in place".to_string(),
            Travel::Walking | Travel::Running => {
                let gait = if self.travel == Travel::Walking { "walking" } else { "running" };
                let direction = match self.direction {
                    Some(Direction::Forward) => "forward",
                    Some(Direction::Backward) => "backward",
                    Some(Direction::Left) => "to the left",
                    Some(Direction::Right) => "to the right",
                    None => "in no clear direction",
                };
                format!("{gait} at {:.1} m/s, {direction}", self.speed_m_s)
            }
        };
        let turn = if self.turn_degrees.abs() < TURN_FROM_DEGREES {
            "no turn".to_string()
        } else {
            format!("{:.0} degrees {}", self.turn_degrees.abs(), if self.turn_degrees > 0.0 { "left" } else { "right" })
        };
        let yes_no = |b: bool| if b { "yes" } else { "no" };
        format!(
            "travels: {travel}; turns: {turn}; hands raised: {}; waving: {}; kick: {}; punch: {}; crouch: {}; bow: {}",
            hands(self.raised),
            hands(self.waving),
            yes_no(self.kick),
            yes_no(self.punch),
            yes_no(self.crouch),
            yes_no(self.bow)
        )
    }
}

/// Which of the pair qualifies.
fn hands(left: bool, right: bool) -> Option<Hands> {
    match (left, right) {
        (true, true) => Some(Hands::Both),
        (true, false) => Some(Hands::Left),
        (false, true) => Some(Hands::Right),
        (false, false) => None,
    }
}

/// The signed angle from `from` to `to` about +Y, degrees, positive anticlockwise from above.
fn heading_change(from: Vec3, to: Vec3) -> f32 {
    let cross = from.cross(to).y;
    cross.atan2(from.dot(to)).to_degrees()
}

/// Side-to-side reversals of a series, each swing at least `swing`.
fn reversals(series: &[f32], swing: f32) -> usize {
    let (mut count, mut anchor, mut rising) = (0, series.first().copied().unwrap_or_default(), None);
    for &value in series {
        let delta = value - anchor;
        if delta.abs() < swing {
            continue;
        }
        let up = delta > 0.0;
        if rising.is_some_and(|was| was != up) {
            count += 1;
        }
        (rising, anchor) = (Some(up), value);
    }
    count
}

impl MotionFacts {
    /// The facts of a window (at least two frames).
    pub fn measure(joints: &JointSequence) -> Result<Self> {
        let frames = joints.frames();
        if frames < 2 {
            return Err(crate::Error::TooShort { frames, needed: 2 });
        }
        let pose = |t: usize| joints.frame(t);
        let start_facing = facing(pose(0));
        let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        // The pelvis path in half-second steps (finer ones would count the sway of each step),
        // each step split along the facing of its time, so that walking a curve is forward.
        let stride = ((joints.fps / 2.0).round() as usize).clamp(1, frames - 1);
        let (mut path, mut ahead, mut leftward) = (0.0, 0.0, 0.0);
        for start in (0..frames - 1).step_by(stride) {
            let end = (start + stride).min(frames - 1);
            let step = flat(pose(end)[PELVIS] - pose(start)[PELVIS]);
            let facing_then = facing(pose(start));
            path += step.length();
            ahead += step.dot(facing_then);
            leftward += facing_then.cross(step).y;
        }
        let seconds = (frames - 1) as f32 / joints.fps;
        let speed_m_s = path / seconds;
        let travel = match speed_m_s {
            s if s < STILL_BELOW_M_S => Travel::InPlace,
            s if s < RUNNING_FROM_M_S => Travel::Walking,
            _ => Travel::Running,
        };
        let direction = (travel != Travel::InPlace).then(|| {
            let angle = f32::atan2(leftward, ahead).to_degrees();
            match angle {
                a if a.abs() <= 45.0 => Direction::Forward,
                a if a.abs() >= 135.0 => Direction::Backward,
                a if a > 0.0 => Direction::Left,
                _ => Direction::Right,
            }
        });
        let turn_degrees = heading_change(start_facing, facing(pose(frames - 1)));
        let floor = (0..frames).map(|t| pose(t)[LEFT_ANKLE].y.min(pose(t)[RIGHT_ANKLE].y)).fold(f32::MAX, f32::min);
        let share = |above: &dyn Fn(usize) -> bool| (0..frames).filter(|&t| above(t)).count() as f32 / frames as f32;
        let raised_left = share(&|t| pose(t)[LEFT_WRIST].y > pose(t)[HEAD].y) >= RAISED_SHARE;
        let raised_right = share(&|t| pose(t)[RIGHT_WRIST].y > pose(t)[HEAD].y) >= RAISED_SHARE;
        // Waving: a hand above its shoulder swinging across the body, measured along the
        // shoulder line so that turning does not count.
        let waves = |wrist: usize, shoulder: usize| {
            let high = share(&|t| pose(t)[wrist].y > pose(t)[shoulder].y) >= RAISED_SHARE;
            let across: Vec<f32> = (0..frames)
                .map(|t| {
                    let p = pose(t);
                    let side = flat(p[LEFT_SHOULDER] - p[RIGHT_SHOULDER]).normalize_or_zero();
                    (p[wrist] - p[shoulder]).dot(side)
                })
                .collect();
            high && reversals(&across, WAVE_SWING_M) >= WAVE_REVERSALS
        };
        let kick = (0..frames).any(|t| {
            let (left, right) = (pose(t)[LEFT_ANKLE].y - floor, pose(t)[RIGHT_ANKLE].y - floor);
            (left > KICK_HEIGHT_M && right < 0.1 && pose(t)[LEFT_ANKLE].y > pose(t)[RIGHT_KNEE].y - 0.1)
                || (right > KICK_HEIGHT_M && left < 0.1 && pose(t)[RIGHT_ANKLE].y > pose(t)[LEFT_KNEE].y - 0.1)
        });
        let punch = (0..frames).any(|t| {
            let p = pose(t);
            let ahead = facing(p);
            [(LEFT_WRIST, LEFT_SHOULDER), (RIGHT_WRIST, RIGHT_SHOULDER)].iter().any(|&(w, s)| (p[w] - p[s]).dot(ahead) > PUNCH_REACH_M && (p[w].y - p[s].y).abs() < 0.25)
        });
        let crouch = (0..frames).any(|t| pose(t)[PELVIS].y - floor < CROUCH_BELOW_M);
        let bow = (0..frames).any(|t| {
            let p = pose(t);
            flat(p[HEAD] - p[PELVIS]).dot(facing(p)) > BOW_AHEAD_M
        });
        Ok(Self {
            speed_m_s,
            travel,
            direction,
            turn_degrees,
            raised: hands(raised_left, raised_right),
            waving: hands(waves(LEFT_WRIST, LEFT_SHOULDER), waves(RIGHT_WRIST, RIGHT_SHOULDER)),
            kick,
            punch,
            crouch,
            bow,
        })
    }
}
