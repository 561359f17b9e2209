//! Errors from files name the file.

use ego4o_lab::data::files::{load_amc, load_bvh, load_joints};

#[test]
fn file_errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("ego4o-bad-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bvh = dir.join("broken.bvh");
    std::fs::write(&bvh, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n").unwrap();
    let message = load_bvh(&bvh).unwrap_err().to_string();
    assert!(message.contains("broken.bvh") && message.contains("line"), "{message}");

    let npy = dir.join("cut.npy");
    std::fs::write(&npy, b"\x93NUMPY\x01\x00").unwrap();
    let message = load_joints(&npy, 20.0).unwrap_err().to_string();
    assert!(message.contains("cut.npy"), "{message}");

    // An AMC names itself and its line; its skeleton is found beside it by name.
    std::fs::write(dir.join("actor.asf"), ":units\n  length 0.45\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n:bonedata\n:hierarchy\n").unwrap();
    let amc = dir.join("actor_jump_001.amc");
    std::fs::write(&amc, ":FULLY-SPECIFIED\n1\nroot 0 1 0 0 0\n").unwrap();
    let message = load_amc(&amc, 120.0).unwrap_err().to_string();
    assert!(message.contains("actor_jump_001.amc") && message.contains("line 3") && message.contains("5 values"), "{message}");
    let orphan = dir.join("nobody_001.amc");
    std::fs::write(&orphan, "1\n").unwrap();
    let message = load_amc(&orphan, 120.0).unwrap_err().to_string();
    assert!(message.contains("nobody_001.amc") && message.contains("no .asf skeleton"), "{message}");

    let missing = load_bvh(dir.join("absent.bvh")).unwrap_err().to_string();
    assert!(missing.contains("absent.bvh"), "{missing}");
    std::fs::remove_dir_all(dir).unwrap();
}
