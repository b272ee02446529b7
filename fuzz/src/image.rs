//! Camera frames of any geometry and encoding, as the reward node's Hough extraction
//! and the policy's pipeline encoder receive them. An input is a 9-byte header
//! (width and height as u16 little-endian, encoding, step rule, endianness flag,
//! encoder size) and the pixel bytes.

use auv_msgs::image::ImageView;
use auv_msgs::sensor_msgs::Image;
use auv_policy::contract::PipelineEncoderMeta;
use auv_policy::{Motion, PipelineEncoder};
use auv_reward::{Extraction, Extractor, ExtractorParams};

const ENCODINGS: &[&str] = &[
    "rgb8", "bgr8", "mono8", "rgba8", "bgra8", "mono16", "yuv422", "", "rgb8\0", "RGB8",
];
/// The policy's input sizes tried: the default, one pixel, a wide strip (upsampling).
const ENCODER_SIZES: &[(usize, usize)] = &[(84, 84), (1, 1), (200, 3)];
const HEADER: usize = 9;

fn image(data: &[u8]) -> Option<(Image, (usize, usize))> {
    if data.len() < HEADER {
        return None;
    }
    let u16_at = |i: usize| u16::from_le_bytes([data[i], data[i + 1]]) as u32;
    let (width, height) = (u16_at(0), u16_at(2));
    let encoding = ENCODINGS[data[4] as usize % ENCODINGS.len()];
    let channels = match encoding {
        "mono8" => 1,
        "mono16" | "yuv422" => 2,
        "rgba8" | "bgra8" => 4,
        _ => 3,
    };
    let packed = width * channels;
    let step = match data[5] % 4 {
        0 => packed,
        1 => packed + u32::from(data[5] >> 2),
        2 => u32::from(data[5]),
        _ => u32::MAX - u32::from(data[5] >> 2),
    };
    let image = Image {
        width,
        height,
        encoding: encoding.into(),
        is_bigendian: data[6] % 2,
        step,
        data: data[HEADER..].to_vec(),
        ..Default::default()
    };
    Some((image, ENCODER_SIZES[data[7] as usize % ENCODER_SIZES.len()]))
}

/// Accepted: a valid frame, extracted and encoded.
pub fn run(data: &[u8]) -> bool {
    let Some((image, (width, height))) = image(data) else {
        return false;
    };
    let Ok(view) = ImageView::of(&image) else {
        return false;
    };
    let mut extractor = Extractor::new(ExtractorParams::default()).expect("default params");
    let mut out = Extraction::default();
    extractor.extract(&view, &mut out);
    let mut encoder = PipelineEncoder::new(PipelineEncoderMeta {
        width,
        height,
        grey_weights: [0.299, 0.587, 0.114],
        centre_line: Some(ExtractorParams::paper()),
    });
    let (mut sensor, mut motion) = (Vec::new(), Vec::new());
    if encoder
        .encode(&view, &Motion::default(), &mut sensor, &mut motion)
        .is_err()
    {
        return false;
    }
    assert_eq!(sensor.len(), width * height, "encoded frame size");
    assert_eq!(motion.len(), 10, "motion with the centre line");
    assert!(
        motion.iter().all(|v| v.is_finite()),
        "encoded centre line is finite"
    );
    assert!(
        sensor.iter().all(|v| v.is_finite()),
        "encoded frame is finite"
    );
    true
}

fn seed(width: u16, height: u16, encoding: u8, step_rule: u8, size: u8) -> Vec<u8> {
    let channels = [3, 3, 1, 4, 4][encoding as usize];
    let mut input = Vec::new();
    input.extend(width.to_le_bytes());
    input.extend(height.to_le_bytes());
    input.extend([encoding, step_rule, 0, size, 0]);
    let len = width as usize * height as usize * channels + 2 * height as usize;
    input.extend((0..len).map(|i| (i * 37 % 251) as u8));
    input
}

pub fn seeds() -> Vec<Vec<u8>> {
    vec![
        seed(40, 30, 0, 0, 0),
        seed(32, 24, 1, 0, 1),
        seed(64, 48, 2, 0, 0),
        seed(16, 12, 3, 1 | (2 << 2), 2),
        seed(20, 10, 4, 0, 0),
    ]
}
