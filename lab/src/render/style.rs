//! What varies between rendered views, drawn at random per window so the image encoder's
//! features cannot lean on one look: the camera's pitch and field of view, skin and clothing
//! colours and cut, the ground's texture, a few boxes around the person, the light.

use glam::Vec3;
use rand::Rng;

/// The camera's pitch below the horizon, degrees (the range for head-worn glasses).
pub const PITCH_DEGREES: std::ops::Range<f32> = 15.0..45.0;
/// The fisheye's field of view across its disc, degrees (Aria-like).
pub const FOV_DEGREES: std::ops::Range<f32> = 110.0..150.0;
const MOST_PROPS: usize = 4;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GroundTexture {
    /// Square tiles of two colours, `tile` metres a side.
    Checker { tile: f32 },
    /// Parallel stripes `width` metres wide, running at `angle` radians.
    Stripes { width: f32, angle: f32 },
    /// Cells of `cell` metres, each one of the two colours at random (gravel, carpet).
    Speckle { cell: f32 },
}

/// A box standing on the ground, placed relative to the person's pelvis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prop {
    /// Horizontal offset from the pelvis (x, z), metres.
    pub offset: (f32, f32),
    pub half_size: Vec3,
    pub yaw: f32,
    pub colour: Vec3,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ViewStyle {
    pub pitch: f32,
    pub fov: f32,
    pub skin: Vec3,
    pub top: Vec3,
    pub bottom: Vec3,
    pub shoes: Vec3,
    /// Forearms bare.
    pub short_sleeves: bool,
    /// Shins bare.
    pub shorts: bool,
    pub ground: GroundTexture,
    pub ground_colours: [Vec3; 2],
    pub props: Vec<Prop>,
    /// Unit vector towards the light.
    pub light: Vec3,
    /// The share of light that reaches surfaces facing away from it.
    pub ambient: f32,
    /// The sky at the horizon and overhead.
    pub sky: [Vec3; 2],
}

fn colour(rng: &mut impl Rng) -> Vec3 {
    Vec3::new(rng.random(), rng.random(), rng.random())
}

/// Skin tones between a light and a dark one.
fn skin(rng: &mut impl Rng) -> Vec3 {
    Vec3::new(0.95, 0.80, 0.69).lerp(Vec3::new(0.33, 0.20, 0.13), rng.random())
}

impl ViewStyle {
    /// A look drawn at random, the camera pitched within [`PITCH_DEGREES`].
    pub fn random(rng: &mut impl Rng) -> Self {
        Self::random_pitched(rng, PITCH_DEGREES)
    }

    /// [`Self::random`] with the camera pitched within `pitch_degrees` below the horizon (the
    /// same draws, so the default range gives the same looks).
    pub fn random_pitched(rng: &mut impl Rng, pitch_degrees: std::ops::Range<f32>) -> Self {
        let ground = match rng.random_range(0..3) {
            0 => GroundTexture::Checker { tile: rng.random_range(0.2..1.0) },
            1 => GroundTexture::Stripes { width: rng.random_range(0.05..0.5), angle: rng.random_range(0.0..std::f32::consts::PI) },
            _ => GroundTexture::Speckle { cell: rng.random_range(0.03..0.3) },
        };
        let props = (0..rng.random_range(0..=MOST_PROPS))
            .map(|_| {
                let half_size = Vec3::new(rng.random_range(0.1..0.6), rng.random_range(0.1..0.8), rng.random_range(0.1..0.6));
                // Clear of the person: beyond arm's reach plus the box's own half diagonal.
                let distance = 0.9 + half_size.x.hypot(half_size.z) + rng.random_range(0.0..3.0);
                let bearing: f32 = rng.random_range(0.0..std::f32::consts::TAU);
                Prop {
                    offset: (distance * bearing.cos(), distance * bearing.sin()),
                    half_size,
                    yaw: rng.random_range(0.0..std::f32::consts::FRAC_PI_2),
                    colour: colour(rng),
                }
            })
            .collect();
        let elevation: f32 = rng.random_range(0.3..1.5);
        let azimuth: f32 = rng.random_range(0.0..std::f32::consts::TAU);
        let sky_tint = colour(rng) * 0.3;
        Self {
            pitch: rng.random_range(pitch_degrees).to_radians(),
            fov: rng.random_range(FOV_DEGREES).to_radians(),
            skin: skin(rng),
            top: colour(rng),
            bottom: colour(rng),
            shoes: colour(rng) * 0.4,
            short_sleeves: rng.random(),
            shorts: rng.random_bool(0.3),
            ground,
            ground_colours: [colour(rng), colour(rng)],
            props,
            light: Vec3::new(elevation.cos() * azimuth.cos(), elevation.sin(), elevation.cos() * azimuth.sin()),
            ambient: rng.random_range(0.2..0.6),
            sky: [Vec3::new(0.75, 0.8, 0.85) * 0.7 + sky_tint, Vec3::new(0.3, 0.5, 0.85) * 0.7 + sky_tint],
        }
    }

    /// The ground's colour at horizontal position (x, z).
    pub fn ground_colour(&self, x: f32, z: f32) -> Vec3 {
        let first = match self.ground {
            GroundTexture::Checker { tile } => ((x / tile).floor() as i64 + (z / tile).floor() as i64).rem_euclid(2) == 0,
            GroundTexture::Stripes { width, angle } => {
                let across = x * angle.cos() + z * angle.sin();
                ((across / width).floor() as i64).rem_euclid(2) == 0
            }
            GroundTexture::Speckle { cell } => cell_hash((x / cell).floor() as i64, (z / cell).floor() as i64).is_multiple_of(2),
        };
        self.ground_colours[if first { 0 } else { 1 }]
    }

    pub fn sky_colour(&self, direction: Vec3) -> Vec3 {
        self.sky[0].lerp(self.sky[1], direction.y.clamp(0.0, 1.0))
    }
}

/// A cell's pseudo-random bits: stable across runs and platforms (SplitMix64's finaliser).
fn cell_hash(x: i64, z: i64) -> u64 {
    let mut h = (x as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (z as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}
