//! ASF/AMC: forward kinematics of a two-bone skeleton against positions computed by hand, and
//! malformed files rejected with the line and the problem.

use ego4o::motion::io::amc::Amc;
use ego4o::motion::io::asf::Asf;
use glam::Vec3;
use wasm_bindgen_test::wasm_bindgen_test;

/// `length 0.0254` makes one unit a metre. The thigh's local frame is turned 90 degrees about z,
/// so its `rx` turns it about the world's y axis.
const TWO_BONES: &str = "# two bones
:version 1.10
:name test
:units
  mass 1.0
  length 0.0254
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name thigh
     direction 0 0 2
     length 10
     axis 0 0 90 XYZ
    dof rx
    limits (-180.0 180.0)
  end
  begin
     id 2
     name shin
     direction 1 0 0
     length 5
     axis 0 0 0 XYZ
    dof rz
    limits (-180.0 180.0)
  end
:hierarchy
  begin
    root thigh
    thigh shin
  end
";

const TWO_FRAMES: &str = ":FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 0 90 0
thigh 90
shin 90
2
root 1 2 3 0 90 0
thigh 0
shin 0
";

fn assert_near(got: Vec3, want: Vec3) {
    assert!((got - want).length() < 1e-5, "got {got}, want {want}");
}

#[wasm_bindgen_test(unsupported = test)]
fn two_bone_forward_kinematics_matches_the_hand_computation() {
    let skeleton = Asf::parse(TWO_BONES).unwrap();
    assert_eq!(skeleton.bone_names().collect::<Vec<_>>(), ["root", "thigh", "shin"]);
    let motion = Amc::parse(TWO_FRAMES, &skeleton).unwrap();
    assert_eq!(motion.frames(), 2);
    // Frame 1: root Ry(90); the thigh's local rotation C Rx(90) C^-1 is Ry(90), so the thigh is
    // turned Ry(180) in the world: +z becomes -z. The shin's Rz(90) turns +x to +y, which Ry(180)
    // keeps.
    let ends = motion.bone_ends(&skeleton, 0);
    assert_near(ends[0], Vec3::new(1.0, 2.0, 3.0));
    assert_near(ends[1], Vec3::new(1.0, 2.0, -7.0));
    assert_near(ends[2], Vec3::new(1.0, 7.0, -7.0));
    // Frame 2: only the root's Ry(90): +z becomes +x, +x becomes -z.
    let ends = motion.bone_ends(&skeleton, 1);
    assert_near(ends[1], Vec3::new(11.0, 2.0, 3.0));
    assert_near(ends[2], Vec3::new(11.0, 2.0, -2.0));
}

#[wasm_bindgen_test(unsupported = test)]
fn inches_scale_by_the_length_multiplier() {
    let skeleton = Asf::parse(&TWO_BONES.replace("length 0.0254", "length 0.45")).unwrap();
    let motion = Amc::parse(TWO_FRAMES, &skeleton).unwrap();
    let metres_per_unit = 0.0254 / 0.45;
    assert_near(motion.bone_ends(&skeleton, 1)[1], Vec3::new(11.0, 2.0, 3.0) * metres_per_unit);
}

fn amc_error(text: &str) -> String {
    let skeleton = Asf::parse(TWO_BONES).unwrap();
    Amc::parse(text, &skeleton).unwrap_err().to_string()
}

fn asf_error(text: &str) -> String {
    Asf::parse(text).unwrap_err().to_string()
}

#[wasm_bindgen_test(unsupported = test)]
fn malformed_amc_names_the_line_and_the_problem() {
    let missing_bone = amc_error("1\nroot 1 2 3 0 90 0\nthigh 90\n2\nroot 1 2 3 0 0 0\nthigh 0\nshin 0\n");
    assert!(missing_bone.contains("line 4") && missing_bone.contains("frame 1 lacks bone 'shin'"), "{missing_bone}");
    let wrong_count = amc_error("1\nroot 1 2 3 0 90 0\nthigh 90 10\nshin 0\n");
    assert!(wrong_count.contains("line 3") && wrong_count.contains("2 values, its dof line declares 1"), "{wrong_count}");
    let nan = amc_error("1\nroot 1 2 3 0 90 0\nthigh nan\nshin 0\n");
    assert!(nan.contains("line 3") && nan.contains("'nan' is not a finite number"), "{nan}");
    let truncated = amc_error("1\nroot 1 2 3 0 90 0\nthigh 90\nshin 0\n2\nroot 1 2 3 0 90 0\n");
    assert!(truncated.contains("line 7") && truncated.contains("frame 2 lacks bone 'thigh'"), "{truncated}");
    let unknown = amc_error("1\nroot 1 2 3 0 90 0\nthigh 90\nshin 0\nfoot 3\n");
    assert!(unknown.contains("line 5") && unknown.contains("bone 'foot' is not in the skeleton"), "{unknown}");
    let empty = amc_error(":FULLY-SPECIFIED\n:DEGREES\n");
    assert!(empty.contains("no frames"), "{empty}");
}

#[wasm_bindgen_test(unsupported = test)]
fn malformed_asf_names_the_line_and_the_problem() {
    let undefined = asf_error(&TWO_BONES.replace("thigh shin", "thigh calf"));
    assert!(undefined.contains("line 35") && undefined.contains("names bone 'calf'"), "{undefined}");
    let orphan = asf_error(&TWO_BONES.replace("    thigh shin\n", ""));
    assert!(orphan.contains("bone 'shin' is not in the :hierarchy"), "{orphan}");
    let bad_dof = asf_error(&TWO_BONES.replace("dof rz", "dof rq"));
    assert!(bad_dof.contains("line 29") && bad_dof.contains("'rq'"), "{bad_dof}");
    let nan = asf_error(&TWO_BONES.replace("length 5", "length NaN"));
    assert!(nan.contains("line 27") && nan.contains("not a finite number"), "{nan}");
    let truncated = asf_error(&TWO_BONES[..TWO_BONES.find("     axis 0 0 0 XYZ").unwrap()]);
    assert!(truncated.contains("truncated"), "{truncated}");
    let no_name = asf_error(&TWO_BONES.replace("     name shin\n", ""));
    assert!(no_name.contains("line 23") && no_name.contains("no 'name'"), "{no_name}");
}
