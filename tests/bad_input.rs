//! Bad input gets a clear error naming the file and the problem, never a panic.

use ego4o::Error;
use ego4o::motion::JointSequence;
use ego4o::motion::io::bvh::{Bvh, LengthUnit};
use ego4o::motion::io::joint_map::JointMap;
use ego4o::motion::io::npy::{read_array, read_joints};
use ego4o::motion::representation::extract_features;
use ego4o::motion::window::windows;
use wasm_bindgen_test::wasm_bindgen_test;

const TINY_BVH: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 0 0 0
1 90 0 0 0 0 10 0 0
";

#[wasm_bindgen_test(unsupported = test)]
fn a_well_formed_bvh_parses_with_its_declared_channels() {
    let bvh = Bvh::parse(TINY_BVH).unwrap();
    assert_eq!(bvh.frames(), 2);
    assert_eq!(bvh.joint_names().collect::<Vec<_>>(), ["Hips", "Spine"]);
    assert!((bvh.fps() - 30.0).abs() < 0.01);
}

#[wasm_bindgen_test(unsupported = test)]
fn malformed_bvh_says_which_line_and_what() {
    let truncated = &TINY_BVH[..TINY_BVH.len() - 10];
    let message = Bvh::parse(truncated).unwrap_err().to_string();
    assert!(message.contains("truncated") && message.contains("line 20"), "{message}");

    let bad_channel = TINY_BVH.replace("Yrotation\n  JOINT", "Wrotation\n  JOINT");
    let message = Bvh::parse(&bad_channel).unwrap_err().to_string();
    assert!(message.contains("unknown channel 'Wrotation'") && message.contains("line 5"), "{message}");

    let nan = TINY_BVH.replace("1 90 0 0 0 0 10 0 0", "1 90 0 nan 0 0 10 0 0");
    let message = Bvh::parse(&nan).unwrap_err().to_string();
    assert!(message.contains("finite number") && message.contains("'nan'"), "{message}");

    assert!(Bvh::parse("").unwrap_err().to_string().contains("ends early"));
}

#[wasm_bindgen_test(unsupported = test)]
fn a_skeleton_without_the_mapped_joints_is_refused() {
    let bvh = Bvh::parse(TINY_BVH).unwrap();
    let message = bvh.to_joints(&JointMap::bandai(), LengthUnit::Auto).unwrap_err().to_string();
    assert!(message.contains("'UpperLeg_L'"), "{message}");
    assert!(bvh.joint_map().is_err());
}

fn npy_header(shape: &str) -> Vec<u8> {
    npy_header_in(shape, false)
}

fn npy_header_in(shape: &str, fortran_order: bool) -> Vec<u8> {
    let order = if fortran_order { "True" } else { "False" };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': {order}, 'shape': {shape}, }}");
    while (header.len() + 11) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    bytes
}

#[wasm_bindgen_test(unsupported = test)]
fn truncated_or_misshapen_npy_is_an_error() {
    let mut whole = npy_header("(2, 22, 3)");
    whole.extend(std::iter::repeat_n(0u8, 2 * 22 * 3 * 4));
    assert_eq!(read_joints(&whole, 20.0).unwrap().frames(), 2);

    let message = read_joints(&whole[..whole.len() - 7], 20.0).unwrap_err().to_string();
    assert!(message.contains("truncated"), "{message}");

    let mut wrong = npy_header("(2, 21, 3)");
    wrong.extend(std::iter::repeat_n(0u8, 2 * 21 * 3 * 4));
    assert!(read_joints(&wrong, 20.0).unwrap_err().to_string().contains("(T, 22, 3)"));
    assert!(read_joints(b"garbage", 20.0).is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn column_major_npy_reads_in_row_major_order() {
    // MATLAB-exported (2, 3): rows [0, 1, 2] and [10, 11, 12], stored column by column.
    let mut bytes = npy_header_in("(2, 3)", true);
    for value in [0.0f32, 10.0, 1.0, 11.0, 2.0, 12.0] {
        bytes.extend(value.to_le_bytes());
    }
    let array = read_array(&bytes).unwrap();
    assert_eq!(array.shape, vec![2, 3]);
    assert_eq!(array.values, vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0]);
}

#[wasm_bindgen_test(unsupported = test)]
fn nan_positions_and_short_clips_are_errors() {
    let mut values = vec![0.5f32; 3 * 22 * 3];
    values[22 * 3 + 5] = f32::NAN;
    match JointSequence::from_flat(20.0, &values) {
        Err(Error::NonFinite { frame: 1, joint: 1 }) => {}
        other => panic!("expected a NaN error at frame 1, joint 1, got {other:?}"),
    }
    let still = JointSequence::from_flat(20.0, &vec![0.5f32; 10 * 22 * 3]).unwrap();
    let message = windows(&still, 64, 64).unwrap_err().to_string();
    assert!(message.contains("10 frames, fewer than the 65"), "{message}");
    assert!(extract_features(&still.slice(0, 1)).is_err());
}

/// A BVH text from (name, parent, offset) rows, every joint with three rotation channels and the
/// root with three position channels as well; one frame with the root at its offset and no
/// rotations.
fn synthetic_bvh(joints: &[(&str, Option<usize>, [f32; 3])]) -> String {
    fn write(joints: &[(&str, Option<usize>, [f32; 3])], index: usize, depth: usize, out: &mut String) {
        let (name, parent, [x, y, z]) = joints[index];
        let pad = "  ".repeat(depth);
        let keyword = if parent.is_none() { "ROOT" } else { "JOINT" };
        let channels = if parent.is_none() {
            "6 Xposition Yposition Zposition Yrotation Xrotation Zrotation"
        } else {
            "3 Yrotation Xrotation Zrotation"
        };
        out.push_str(&format!("{pad}{keyword} {name}\n{pad}{{\n{pad}  OFFSET {x} {y} {z}\n{pad}  CHANNELS {channels}\n"));
        for child in (0..joints.len()).filter(|&c| joints[c].1 == Some(index)) {
            write(joints, child, depth + 1, out);
        }
        out.push_str(&format!("{pad}}}\n"));
    }
    let mut text = String::from("HIERARCHY\n");
    write(joints, 0, 0, &mut text);
    let [x, y, z] = joints[0].2;
    let rotations = vec!["0"; 3 * joints.len()].join(" ");
    text + &format!("MOTION\nFrames: 1\nFrame Time: 0.008333\n{x} {y} {z} {rotations}\n")
}

#[wasm_bindgen_test(unsupported = test)]
fn a_cmu_style_skeleton_maps_onto_smpl() {
    let rows: Vec<(&str, Option<usize>, [f32; 3])> = vec![
        ("Hips", None, [0.0, 90.0, 0.0]),
        ("LeftUpLeg", Some(0), [10.0, 0.0, 0.0]),
        ("LeftLeg", Some(1), [0.0, -40.0, 0.0]),
        ("LeftFoot", Some(2), [0.0, -40.0, 0.0]),
        ("LeftToeBase", Some(3), [0.0, -5.0, 12.0]),
        ("RightUpLeg", Some(0), [-10.0, 0.0, 0.0]),
        ("RightLeg", Some(5), [0.0, -40.0, 0.0]),
        ("RightFoot", Some(6), [0.0, -40.0, 0.0]),
        ("RightToeBase", Some(7), [0.0, -5.0, 12.0]),
        ("LowerBack", Some(0), [0.0, 10.0, 0.0]),
        ("Spine", Some(9), [0.0, 12.0, 0.0]),
        ("Spine1", Some(10), [0.0, 12.0, 0.0]),
        ("Neck", Some(11), [0.0, 15.0, 0.0]),
        ("Head", Some(12), [0.0, 10.0, 0.0]),
        ("LeftShoulder", Some(11), [5.0, 12.0, 0.0]),
        ("LeftArm", Some(14), [12.0, 0.0, 0.0]),
        ("LeftForeArm", Some(15), [26.0, 0.0, 0.0]),
        ("LeftHand", Some(16), [25.0, 0.0, 0.0]),
        ("RightShoulder", Some(11), [-5.0, 12.0, 0.0]),
        ("RightArm", Some(18), [-12.0, 0.0, 0.0]),
        ("RightForeArm", Some(19), [-26.0, 0.0, 0.0]),
        ("RightHand", Some(20), [-25.0, 0.0, 0.0]),
    ];
    let bvh = Bvh::parse(&synthetic_bvh(&rows)).unwrap();
    assert!((bvh.fps() - 120.0).abs() < 0.1);
    let map = bvh.joint_map().unwrap();
    assert_eq!(map.name, "cmu");
    let joints = bvh.to_joints(&map, LengthUnit::Auto).unwrap();
    let pose = joints.frame(0);
    // Centimetres became metres: pelvis at 0.9 m, left wrist at x = 0.05 + 0.12 + 0.26 + 0.25.
    assert!((pose[0].y - 0.9).abs() < 1e-5);
    assert!((pose[20].x - 0.68).abs() < 1e-5, "{}", pose[20].x);
    assert!((pose[15].y - (0.9 + 0.10 + 0.12 + 0.12 + 0.15 + 0.10)).abs() < 1e-5);
}

#[wasm_bindgen_test(unsupported = test)]
fn rotation_channels_compose_in_declared_order() {
    // Root turned 90 degrees about Y: the spine offset (0, 10, 0) stays, a sideways (10, 0, 0)
    // child offset turns onto -Z.
    let text = TINY_BVH
        .replace("OFFSET 0 10 0\n    CHANNELS", "OFFSET 10 0 0\n    CHANNELS")
        .replace("0 90 0 0 0 0 0 0 0", "0 90 0 0 0 90 0 0 0");
    let bvh = Bvh::parse(&text).unwrap();
    let map = JointMap::bandai();
    assert!(bvh.to_joints(&map, LengthUnit::Metres).is_err());
    let frames = bvh.world_positions(0).unwrap();
    assert!(bvh.world_positions(2).is_err());
    assert!((frames[1] - glam::Vec3::new(0.0, 90.0, -10.0)).length() < 1e-4, "{:?}", frames[1]);
}

/// `TINY_BVH` with its motion section replaced.
fn tiny_bvh_with_motion(motion: &str) -> String {
    format!("{}{motion}", &TINY_BVH[..TINY_BVH.find("MOTION").unwrap()])
}

#[wasm_bindgen_test(unsupported = test)]
fn a_bvh_frame_count_sizes_nothing_before_the_frames_are_there() {
    // Found by fuzzing: 4e9 declared frames aborted on a 96 GB allocation, u64::MAX overflowed it.
    for frames in ["4000000000", "18446744073709551615"] {
        let text = tiny_bvh_with_motion(&format!("MOTION\nFrames: {frames}\nFrame Time: 0.03\n0 0 0 0 0 0 0 0 0\n"));
        let message = Bvh::parse(&text).unwrap_err().to_string();
        assert!(message.contains("line 17"), "{message}");
    }
    let text = tiny_bvh_with_motion("MOTION\nFrames: 300000\nFrame Time: 0.03\n0 0 0 0 0 0 0 0 0\n");
    assert!(Bvh::parse(&text).unwrap_err().to_string().contains("truncated"));
}

#[wasm_bindgen_test(unsupported = test)]
fn a_hierarchy_nested_twenty_thousand_deep_is_refused_without_recursion() {
    let depth = 20_000;
    let mut text = String::from("HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\n");
    for joint in 1..depth {
        text.push_str(&format!("JOINT J{joint}\n{{\nOFFSET 0 1 0\n"));
    }
    text.push_str(&"}\n".repeat(depth));
    text.push_str("MOTION\nFrames: 0\nFrame Time: 0.03\n");
    let message = Bvh::parse(&text).unwrap_err().to_string();
    assert!(message.contains("more than 1024 joints"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_clip_that_would_resample_past_the_frame_limit_is_an_error() {
    // Found by fuzzing: `Frame Time: 1000` took gigabytes to resample to 20 fps.
    let slow = JointSequence::from_flat(0.001, &vec![0.5f32; 20 * 22 * 3]).unwrap();
    let message = slow.resample(20.0).unwrap_err().to_string();
    assert!(message.contains("more than the limit of 360000"), "{message}");
    assert!((20_000..=20_001).contains(&slow.slice(0, 2).resample(20.0).unwrap().frames()));
}

#[wasm_bindgen_test(unsupported = test)]
fn an_npy_header_of_unclosed_brackets_is_refused_at_once() {
    // Found by fuzzing: 20 unclosed dicts held the header parser over 20 s.
    let header = format!("{{'descr': {}", "{'a': ".repeat(20));
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    let message = read_array(&bytes).unwrap_err().to_string();
    assert!(message.contains("more than 4 deep"), "{message}");

    // Found by fuzzing: a shape whose product overflows made npyz panic.
    let mut overflowing = npy_header("(170, 22, 18446744073709551615)");
    overflowing.extend([0u8; 64]);
    assert!(read_array(&overflowing).unwrap_err().to_string().contains("fits in 64 bits"));

    let mut huge = npy_header("(100000000, 22, 3)");
    huge.extend([0u8; 64]);
    assert!(read_array(&huge).unwrap_err().to_string().contains("truncated"));
}
