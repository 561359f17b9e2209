//! Egocentric views rendered from motion capture, for the image token's training (no egocentric
//! data with body pose is obtainable here; xR-EgoPose and UnrealEgo render theirs too): a
//! fisheye camera on the head joint ([`camera`]), the body as shaded capsules around its bones
//! with hands as spheres, a textured ground and a few boxes ([`style`] draws their look at
//! random), ray cast per pixel ([`shapes`]). Deterministic: the same pose and style give the same
//! bytes. No shadows or anti-aliasing: the image encoder sees 224 x 224 and the cost stays low.

pub mod camera;
pub mod features;
pub mod shapes;
pub mod sheet;
pub mod style;
pub mod window;

use ego4o::motion::skeleton::{FACE_JOINTS, JOINT_COUNT, PARENTS};
use glam::Vec3;

use camera::HeadCamera;
use shapes::{Hit, Ray};
use style::ViewStyle;

/// Width and height of a rendered view (the image encoder's input).
pub const VIEW_SIZE: usize = 224;
/// Nothing nearer the eyes than this is drawn (metres): the camera sits inside the head.
const NEAR: f32 = 0.05;
const HEAD: usize = 15;
const WRISTS: [usize; 2] = [20, 21];
/// The spine's bones (pelvis to the top of the spine), each drawn as two capsules this far either
/// side of it (metres): a torso wider than it is deep, so an eye a few centimetres ahead of the
/// chest sees the feet beyond it, as a head camera does.
const TORSO_HALF_WIDTH: f32 = 0.06;
const SPINE: [usize; 3] = [3, 6, 9];
/// A hand's centre beyond its wrist along the forearm, and its radius (metres).
const HAND_REACH: f32 = 0.08;
const HAND_RADIUS: f32 = 0.05;

/// What a pixel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// Beyond the fisheye's disc.
    Outside,
    Sky,
    Ground,
    Prop,
    Torso,
    LeftArm,
    RightArm,
    LeftHand,
    RightHand,
    LeftLeg,
    RightLeg,
}

/// A rendered view: RGBA bytes row by row (as a canvas's `ImageData` holds them) and what each
/// pixel shows.
pub struct EgoView {
    pub rgba: Vec<u8>,
    pub surfaces: Vec<Surface>,
}

impl EgoView {
    /// Pixels showing `surface`.
    pub fn count(&self, surface: Surface) -> usize {
        self.surfaces.iter().filter(|s| **s == surface).count()
    }
}

/// The surface and the thickness (metres) of the bone ending at each joint; the neck-to-head
/// bone is not drawn (the camera is inside it).
fn bone_look(joint: usize) -> (Surface, f32) {
    match joint {
        1 | 2 => (Surface::Torso, 0.10),
        // The spine's bones are drawn as a pair side by side (see `TORSO_HALF_WIDTH`).
        3 => (Surface::Torso, 0.085),
        6 | 9 => (Surface::Torso, 0.09),
        12..=14 => (Surface::Torso, 0.07),
        16 => (Surface::LeftArm, 0.065),
        17 => (Surface::RightArm, 0.065),
        18 => (Surface::LeftArm, 0.05),
        19 => (Surface::RightArm, 0.05),
        20 => (Surface::LeftArm, 0.04),
        21 => (Surface::RightArm, 0.04),
        4 => (Surface::LeftLeg, 0.075),
        5 => (Surface::RightLeg, 0.075),
        7 => (Surface::LeftLeg, 0.055),
        8 => (Surface::RightLeg, 0.055),
        10 => (Surface::LeftLeg, 0.045),
        _ => (Surface::RightLeg, 0.045),
    }
}

enum Shape {
    Capsule { a: Vec3, b: Vec3, radius: f32 },
    Sphere { centre: Vec3, radius: f32 },
    Box { centre: Vec3, half_size: Vec3, yaw: f32 },
}

struct Part {
    shape: Shape,
    surface: Surface,
    colour: Vec3,
}

impl Part {
    fn hit(&self, ray: &Ray) -> Option<Hit> {
        match self.shape {
            Shape::Capsule { a, b, radius } => shapes::capsule(ray, a, b, radius, NEAR),
            Shape::Sphere { centre, radius } => shapes::sphere(ray, centre, radius, NEAR),
            Shape::Box { centre, half_size, yaw } => shapes::upright_box(ray, centre, half_size, yaw, NEAR),
        }
    }
}

fn body_colour(joint: usize, style: &ViewStyle) -> Vec3 {
    match joint {
        12 => style.skin,
        20 | 21 if style.short_sleeves => style.skin,
        7 | 8 if style.shorts => style.skin,
        10 | 11 => style.shoes,
        1 | 2 | 4 | 5 | 7 | 8 => style.bottom,
        _ => style.top,
    }
}

fn scene(pose: &[Vec3], floor: f32, style: &ViewStyle) -> Vec<Part> {
    let (right_hip, left_hip, right_shoulder, left_shoulder) = FACE_JOINTS;
    let across = ((pose[left_hip] - pose[right_hip]) + (pose[left_shoulder] - pose[right_shoulder])).try_normalize().unwrap_or(Vec3::X);
    let mut parts: Vec<Part> = (1..JOINT_COUNT)
        .filter(|&joint| joint != HEAD)
        .flat_map(|joint| {
            let parent = PARENTS[joint].expect("only the pelvis has no parent");
            let (surface, radius) = bone_look(joint);
            let colour = body_colour(joint, style);
            let sides: &[f32] = if SPINE.contains(&joint) { &[-TORSO_HALF_WIDTH, TORSO_HALF_WIDTH] } else { &[0.0] };
            sides.iter().map(move |&side| {
                let shift = across * side;
                Part { shape: Shape::Capsule { a: pose[parent] + shift, b: pose[joint] + shift, radius }, surface, colour }
            })
        })
        .collect();
    for (wrist, surface) in WRISTS.into_iter().zip([Surface::LeftHand, Surface::RightHand]) {
        let elbow = PARENTS[wrist].expect("a wrist has an elbow");
        let along = (pose[wrist] - pose[elbow]).try_normalize().unwrap_or(Vec3::NEG_Y);
        let centre = pose[wrist] + along * HAND_REACH;
        parts.push(Part { shape: Shape::Sphere { centre, radius: HAND_RADIUS }, surface, colour: style.skin });
    }
    for prop in &style.props {
        let centre = Vec3::new(pose[0].x + prop.offset.0, floor + prop.half_size.y, pose[0].z + prop.offset.1);
        let shape = Shape::Box { centre, half_size: prop.half_size, yaw: prop.yaw };
        parts.push(Part { shape, surface: Surface::Prop, colour: prop.colour });
    }
    parts
}

/// The view from the head of `pose` (22 joints, metres, Y up) standing on the floor at height
/// `floor`, in `style`.
pub fn render(pose: &[Vec3], floor: f32, style: &ViewStyle) -> EgoView {
    assert_eq!(pose.len(), JOINT_COUNT, "a pose is 22 joints");
    let camera = HeadCamera::on(pose, style.pitch, style.fov);
    let parts = scene(pose, floor, style);
    let mut rgba = Vec::with_capacity(VIEW_SIZE * VIEW_SIZE * 4);
    let mut surfaces = Vec::with_capacity(VIEW_SIZE * VIEW_SIZE);
    for row in 0..VIEW_SIZE {
        for column in 0..VIEW_SIZE {
            let (surface, colour) = match camera.ray(column, row, VIEW_SIZE) {
                None => (Surface::Outside, Vec3::ZERO),
                Some(ray) => shade(&ray, &parts, floor, style),
            };
            let [r, g, b] = colour.to_array().map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
            rgba.extend_from_slice(&[r, g, b, 255]);
            surfaces.push(surface);
        }
    }
    EgoView { rgba, surfaces }
}

fn shade(ray: &Ray, parts: &[Part], floor: f32, style: &ViewStyle) -> (Surface, Vec3) {
    let nearest = parts
        .iter()
        .filter_map(|part| part.hit(ray).map(|hit| (hit, part)))
        .min_by(|(a, _), (b, _)| a.distance.total_cmp(&b.distance));
    let ground = shapes::ground(ray, floor, NEAR);
    let lit = |colour: Vec3, normal: Vec3| colour * (style.ambient + (1.0 - style.ambient) * normal.dot(style.light).max(0.0));
    match (nearest, ground) {
        (Some((hit, part)), ground) if ground.is_none_or(|g| hit.distance < g.distance) => (part.surface, lit(part.colour, hit.normal)),
        (_, Some(hit)) => {
            let at = ray.at(hit.distance);
            (Surface::Ground, lit(style.ground_colour(at.x, at.z), hit.normal))
        }
        _ => (Surface::Sky, style.sky_colour(ray.direction)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ego4o::motion::skeleton::{CANONICAL_BONE_LENGTHS, REST_DIRECTIONS};
    use rand::SeedableRng;
    use rand::rngs::SmallRng;

    /// The rest pose standing on the floor, facing +Z (its left is +X), the head upright above
    /// the neck, both arms' bones (upper arm and forearm) pointing along `arms`.
    pub(super) fn pose_with_arms(arms: Vec3) -> Vec<Vec3> {
        let mut pose = vec![Vec3::new(0.0, 0.95, 0.0); JOINT_COUNT];
        for joint in 1..JOINT_COUNT {
            let parent = PARENTS[joint].unwrap();
            let direction = match joint {
                HEAD => Vec3::Y,
                18..=21 => arms,
                _ => Vec3::from(REST_DIRECTIONS[joint]),
            };
            pose[joint] = pose[parent] + direction * CANONICAL_BONE_LENGTHS[joint];
        }
        pose
    }

    fn plain_style(pitch_degrees: f32, fov_degrees: f32) -> ViewStyle {
        let mut style = ViewStyle::random(&mut SmallRng::seed_from_u64(7));
        style.pitch = pitch_degrees.to_radians();
        style.fov = fov_degrees.to_radians();
        style.props.clear();
        style
    }

    fn floor_of(pose: &[Vec3]) -> f32 {
        pose.iter().map(|p| p.y).fold(f32::MAX, f32::min) - 0.04
    }

    #[test]
    fn arms_reaching_forward_put_both_hands_in_view_each_on_its_side() {
        let pose = pose_with_arms(Vec3::Z);
        let view = render(&pose, floor_of(&pose), &plain_style(30.0, 120.0));
        let (left, right) = (view.count(Surface::LeftHand), view.count(Surface::RightHand));
        assert!(left > 100 && right > 100, "hands seen in {left} and {right} pixels");
        let mean_column = |surface| {
            let columns: Vec<usize> = (0..view.surfaces.len()).filter(|i| view.surfaces[*i] == surface).map(|i| i % VIEW_SIZE).collect();
            columns.iter().sum::<usize>() as f32 / columns.len() as f32
        };
        assert!(mean_column(Surface::LeftHand) < VIEW_SIZE as f32 / 2.0);
        assert!(mean_column(Surface::RightHand) > VIEW_SIZE as f32 / 2.0);
    }

    #[test]
    fn hands_raised_overhead_are_out_of_view() {
        let pose = pose_with_arms(Vec3::Y);
        let view = render(&pose, floor_of(&pose), &plain_style(30.0, 120.0));
        assert_eq!(view.count(Surface::LeftHand) + view.count(Surface::RightHand), 0);
        assert!(view.count(Surface::Ground) > 1000 && view.count(Surface::Sky) > 100);
    }

    #[test]
    fn looking_down_steeply_shows_the_torso_and_a_leg_stepping_forward() {
        let mut pose = pose_with_arms(Vec3::NEG_Y);
        // The left thigh swung 45 degrees forward, the shin and foot following it.
        let offset = pose[1] + Vec3::new(0.0, -1.0, 1.0).normalize() * CANONICAL_BONE_LENGTHS[4] - pose[4];
        for joint in [4, 7, 10] {
            pose[joint] += offset;
        }
        let view = render(&pose, floor_of(&pose), &plain_style(45.0, 150.0));
        assert!(view.count(Surface::LeftLeg) > 100, "the stepping leg in {} pixels", view.count(Surface::LeftLeg));
        assert!(view.count(Surface::Torso) > 100);
        // The disc inside the square: pi/4 of the pixels.
        let inside = VIEW_SIZE * VIEW_SIZE - view.count(Surface::Outside);
        assert!((inside as f32 / (VIEW_SIZE * VIEW_SIZE) as f32 - std::f32::consts::FRAC_PI_4).abs() < 0.01);
    }

    #[test]
    fn a_point_projects_onto_the_pixel_whose_ray_meets_it() {
        let pose = pose_with_arms(Vec3::Z);
        let style = plain_style(30.0, 120.0);
        let camera = HeadCamera::on(&pose, style.pitch, style.fov);
        let hand = pose[21] + (pose[21] - pose[19]).normalize() * HAND_REACH;
        let (column, row) = camera.project(hand, VIEW_SIZE).expect("the reaching hand is in view");
        let view = render(&pose, floor_of(&pose), &style);
        assert_eq!(view.surfaces[row as usize * VIEW_SIZE + column as usize], Surface::RightHand);
        let ray = camera.ray(column as usize, row as usize, VIEW_SIZE).unwrap();
        let distance = (hand - ray.origin).length();
        assert!((ray.at(distance) - hand).length() < 0.02);
    }

    #[test]
    fn the_same_pose_and_seed_give_the_same_bytes() {
        let pose = pose_with_arms(Vec3::new(0.0, -0.5, 1.0).normalize());
        let draw = |seed| render(&pose, floor_of(&pose), &ViewStyle::random(&mut SmallRng::seed_from_u64(seed))).rgba;
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }
}
