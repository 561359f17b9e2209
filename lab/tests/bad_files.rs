//! Errors from files name the file.

use ego4o_lab::data::files::load_bvh;
use ego4o_lab::data::files::load_joints;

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

    let missing = load_bvh(dir.join("absent.bvh")).unwrap_err().to_string();
    assert!(missing.contains("absent.bvh"), "{missing}");
    std::fs::remove_dir_all(dir).unwrap();
}
