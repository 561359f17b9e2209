//! Metrics of `evaluation-protocol.md`: MPJPE (root-relative), PA-MPJPE (Procrustes with
//! rotation, translation and scale per frame), root error and jitter.

use glam::{DMat3, DVec3, Vec3};

use ego4o::motion::JointSequence;
use ego4o::motion::skeleton::JOINT_COUNT;

fn mean_frame_error(
    predicted: &JointSequence,
    truth: &JointSequence,
    per_frame: impl Fn(&[Vec3], &[Vec3]) -> f64,
) -> f64 {
    let frames = predicted.frames().min(truth.frames());
    if frames == 0 {
        return f64::NAN;
    }
    (0..frames)
        .map(|t| per_frame(predicted.frame(t), truth.frame(t)))
        .sum::<f64>()
        / frames as f64
}

/// Mean joint distance after subtracting each frame's pelvis from both poses, in metres.
pub fn mpjpe(predicted: &JointSequence, truth: &JointSequence) -> f64 {
    mean_over(&per_joint_errors(predicted, truth), 0..JOINT_COUNT)
}

/// The mean of [`per_joint_errors`] over some of the joints (a body part's, say), in metres.
pub fn mean_over(errors: &[f64; JOINT_COUNT], joints: impl IntoIterator<Item = usize>) -> f64 {
    let (sum, count) = joints.into_iter().fold((0.0, 0usize), |(sum, count), j| (sum + errors[j], count + 1));
    sum / count as f64
}

/// Each joint's mean root-relative distance over the frames, in metres (0 for the pelvis).
pub fn per_joint_errors(predicted: &JointSequence, truth: &JointSequence) -> [f64; JOINT_COUNT] {
    let mut errors = [0.0; JOINT_COUNT];
    let frames = predicted.frames().min(truth.frames());
    for t in 0..frames {
        let (p, g) = (predicted.frame(t), truth.frame(t));
        for (j, error) in errors.iter_mut().enumerate() {
            *error += ((p[j] - p[0]) - (g[j] - g[0])).length() as f64 / frames as f64;
        }
    }
    errors
}

/// The largest distance between corresponding joints of two sequences, in metres.
pub fn max_joint_distance(a: &JointSequence, b: &JointSequence) -> f32 {
    a.positions().iter().zip(b.positions()).map(|(p, q)| (*p - *q).length()).fold(0.0, f32::max)
}

/// Mean joint distance after the best similarity transform of each predicted frame.
pub fn pa_mpjpe(predicted: &JointSequence, truth: &JointSequence) -> f64 {
    mean_frame_error(predicted, truth, aligned_pose_error)
}

/// One pose's mean joint distance from the truth after the similarity transform that best maps it
/// there, in metres (any number of joints).
pub fn aligned_pose_error(predicted: &[Vec3], truth: &[Vec3]) -> f64 {
    let aligned = procrustes(predicted, truth);
    aligned.iter().zip(truth).map(|(a, g)| (*a - g.as_dvec3()).length()).sum::<f64>() / truth.len() as f64
}

/// Mean pelvis distance (global drift), in metres.
pub fn root_error(predicted: &JointSequence, truth: &JointSequence) -> f64 {
    mean_frame_error(predicted, truth, |p, g| (p[0] - g[0]).length() as f64)
}

/// Mean norm of the third difference of global joint positions times fps^3, in km/s^3.
pub fn jitter(motion: &JointSequence) -> f64 {
    let frames = motion.frames();
    if frames < 4 {
        return f64::NAN;
    }
    let fps3 = (motion.fps as f64).powi(3);
    let mut total = 0.0;
    for t in 0..frames - 3 {
        let (a, b, c, d) = (motion.frame(t), motion.frame(t + 1), motion.frame(t + 2), motion.frame(t + 3));
        for j in 0..JOINT_COUNT {
            total += (d[j] - 3.0 * c[j] + 3.0 * b[j] - a[j]).length() as f64 * fps3;
        }
    }
    total / ((frames - 3) * JOINT_COUNT) as f64 / 1000.0
}

/// The similarity transform (Horn's quaternion method) that best maps `source` onto `target`,
/// applied to `source`.
pub fn procrustes(source: &[Vec3], target: &[Vec3]) -> Vec<DVec3> {
    let n = source.len() as f64;
    let mean = |points: &[Vec3]| points.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n;
    let (source_mean, target_mean) = (mean(source), mean(target));
    let xs: Vec<DVec3> = source.iter().map(|p| p.as_dvec3() - source_mean).collect();
    let ys: Vec<DVec3> = target.iter().map(|p| p.as_dvec3() - target_mean).collect();
    let mut m = [[0.0f64; 3]; 3];
    for (x, y) in xs.iter().zip(&ys) {
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += x[a] * y[b];
            }
        }
    }
    let (sxx, sxy, sxz) = (m[0][0], m[0][1], m[0][2]);
    let (syx, syy, syz) = (m[1][0], m[1][1], m[1][2]);
    let (szx, szy, szz) = (m[2][0], m[2][1], m[2][2]);
    let horn = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let q = largest_eigenvector(horn);
    let rotation = DMat3::from_quat(glam::DQuat::from_xyzw(q[1], q[2], q[3], q[0]).normalize());
    let rotated: Vec<DVec3> = xs.iter().map(|x| rotation * *x).collect();
    let spread: f64 = xs.iter().map(|x| x.length_squared()).sum();
    let scale = if spread > 1e-12 {
        rotated.iter().zip(&ys).map(|(r, y)| r.dot(*y)).sum::<f64>() / spread
    } else {
        1.0
    };
    rotated.iter().map(|r| *r * scale + target_mean).collect()
}

/// Eigenvector of the largest eigenvalue of a symmetric 4x4 matrix, by Jacobi rotations.
fn largest_eigenvector(mut a: [[f64; 4]; 4]) -> [f64; 4] {
    let mut v = [[0.0f64; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..64 {
        let off: f64 = (0..3)
            .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-22 {
            break;
        }
        for p in 0..3 {
            for q in p + 1..4 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                let t = sign / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..4 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let best = (0..4).max_by(|&i, &j| a[i][i].total_cmp(&a[j][j])).unwrap_or(0);
    [v[0][best], v[1][best], v[2][best], v[3][best]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    fn pose(offset: Vec3, rotation: Quat, scale: f32) -> JointSequence {
        let base: Vec<Vec3> = (0..JOINT_COUNT)
            .map(|j| Vec3::new((j as f32).sin(), j as f32 * 0.1, (j as f32 * 0.7).cos()))
            .collect();
        JointSequence::new(20.0, base.iter().map(|p| rotation * *p * scale + offset).collect()).unwrap()
    }

    #[test]
    fn procrustes_removes_similarity_transforms() {
        let truth = pose(Vec3::ZERO, Quat::IDENTITY, 1.0);
        let moved = pose(Vec3::new(1.0, 2.0, 3.0), Quat::from_euler(glam::EulerRot::YXZ, 0.7, -0.3, 1.1), 1.3);
        assert!(pa_mpjpe(&moved, &truth) < 1e-5);
        assert!(mpjpe(&moved, &truth) > 0.1);
    }

    #[test]
    fn mpjpe_ignores_translation_only() {
        let truth = pose(Vec3::ZERO, Quat::IDENTITY, 1.0);
        let moved = pose(Vec3::new(1.0, 0.0, -2.0), Quat::IDENTITY, 1.0);
        assert!(mpjpe(&moved, &truth) < 1e-6);
        assert!((root_error(&moved, &truth) - 5f64.sqrt()).abs() < 1e-5);
    }
}
