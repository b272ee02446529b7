//! `reward_node extract` reads the pictures users bring through the image crate: a
//! rendered frame as PNG and as JPEG gives the same centre line (to JPEG's loss), and
//! a file that is no picture is refused by name.

use std::path::{Path, PathBuf};
use std::process::Command;

/// extract --json on `pictures`: its output.
fn extract(pictures: &[&Path]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_reward_node"))
        .arg("extract")
        .args(pictures)
        .arg("--json")
        .output()
        .unwrap()
}

#[test]
fn png_and_jpeg_give_the_same_centre_line_and_a_non_picture_is_named() {
    let png = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/images/camera_clear.png");
    let jpeg = std::env::temp_dir().join(format!("auv_extract_{}.jpg", std::process::id()));
    image::open(&png).unwrap().to_rgb8().save(&jpeg).unwrap();
    let out = extract(&[&png, &jpeg]);
    std::fs::remove_file(&jpeg).unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (a, b) = (&rows[0], &rows[1]);
    assert_eq!(a["detected"], true);
    assert_eq!(b["detected"], true);
    let heading = |r: &serde_json::Value| r["heading_deg"].as_f64().unwrap();
    assert!(
        (heading(a) - heading(b)).abs() < 1.0,
        "PNG {} deg, JPEG {} deg",
        heading(a),
        heading(b)
    );
    let readme = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../README.md");
    let out = extract(&[&readme]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("README.md: not a readable image (PNG or JPEG)"),
        "{stderr}"
    );
}
