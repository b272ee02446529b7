//! Bag throughput for 640x480 rgb8 images (`cargo bench -p auv_bag`): writing (CDR
//! encode + MCAP write) and reading (every message's bytes) under none/zstd/lz4, and
//! the Python `mcap` reader on the same files in the same run, as a ratio. Set
//! AUV_VENV for the Python side (skipped without it). Frames: a smooth gradient with
//! a little noise, about as compressible as an underwater camera image.

use auv_bag::{BagReader, BagWriter, Compression, TopicSpec, WriterOptions};
use auv_msgs::sensor_msgs::Image;
use auv_msgs::std_msgs::Header;
use std::ops::ControlFlow;
use std::time::Instant;

const FRAMES: u64 = 150;
const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;

fn frame(k: u64, noise: &mut u64) -> Image {
    let mut data = Vec::with_capacity((WIDTH * HEIGHT * 3) as usize);
    for y in 0..HEIGHT as u64 {
        for x in 0..WIDTH as u64 {
            *noise ^= *noise << 13;
            *noise ^= *noise >> 7;
            *noise ^= *noise << 17;
            let n = (*noise & 7) as u8;
            data.push(((x / 3 + k) % 256) as u8 ^ n);
            data.push(((y / 2 + 40) % 256) as u8 ^ n);
            data.push((((x + y) / 5 + 90) % 256) as u8 ^ n);
        }
    }
    Image {
        header: Header::default(),
        height: HEIGHT,
        width: WIDTH,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: WIDTH * 3,
        data,
    }
}

fn python_read(file: &std::path::Path) -> Option<(f64, u64)> {
    let venv = std::env::var("AUV_VENV").ok()?;
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/python/bench_read_mcap.py"
    );
    let out = std::process::Command::new(format!("{venv}/bin/python"))
        .arg(script)
        .arg(file)
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(text.trim()).ok()?;
    Some((v["seconds"].as_f64()?, v["bytes"].as_u64()?))
}

fn main() {
    let mut noise = 0x9E37_79B9_7F4A_7C15u64;
    let frames: Vec<Image> = (0..8).map(|k| frame(k, &mut noise)).collect();
    let root = std::env::temp_dir().join(format!("auv_bag_bench_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    println!(
        "{FRAMES} frames of {WIDTH}x{HEIGHT} rgb8 ({:.1} MB each)",
        frames[0].data.len() as f64 / 1e6
    );
    for compression in [Compression::None, Compression::Zstd, Compression::Lz4] {
        let dir = root.join(format!("{compression:?}"));
        let options = WriterOptions {
            compression,
            ..Default::default()
        };
        let start = Instant::now();
        let mut writer = BagWriter::create(&dir, options).expect("create bag");
        let id = writer
            .add_topic(TopicSpec::known(
                "/girona500/camera/image_raw",
                "sensor_msgs/msg/Image",
            ))
            .expect("topic");
        for k in 0..FRAMES {
            let mut image = frames[(k % 8) as usize].clone();
            image.header.stamp =
                auv_msgs::builtin_interfaces::Time::from_nanos(k as i64 * 33_333_333);
            let data = auv_msgs::encode(&image).expect("encode");
            let t = k * 33_333_333;
            writer.write(id, t, t, &data).expect("write");
        }
        let payload = writer.payload_bytes();
        let meta = writer.finish().expect("finish");
        let write_s = start.elapsed().as_secs_f64();
        let file = dir.join(&meta.relative_file_paths[0]);
        let file_mb = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;

        let start = Instant::now();
        let mut read_bytes = 0u64;
        let report = BagReader::open(&file)
            .expect("open")
            .read(|m| {
                read_bytes += m.data.len() as u64;
                ControlFlow::Continue(())
            })
            .expect("read");
        let read_s = start.elapsed().as_secs_f64();
        assert_eq!(report.messages, FRAMES);
        let mb = payload as f64 / 1e6;
        print!(
            "{compression:?}: file {file_mb:.0} MB; write {:.0} MB/s ({:.0} frames/s); read {:.0} MB/s ({:.0} msgs/s)",
            mb / write_s,
            FRAMES as f64 / write_s,
            read_bytes as f64 / 1e6 / read_s,
            FRAMES as f64 / read_s
        );
        match python_read(&file) {
            Some((py_s, py_bytes)) => {
                assert_eq!(py_bytes, read_bytes, "python read the same bytes");
                println!(
                    "; python mcap {:.0} MB/s, ours/python {:.1}x",
                    py_bytes as f64 / 1e6 / py_s,
                    py_s / read_s
                );
            }
            None => println!("; python mcap skipped (AUV_VENV unset or failed)"),
        }
    }
    let _ = std::fs::remove_dir_all(&root);
}
