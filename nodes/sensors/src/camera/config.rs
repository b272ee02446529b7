//! The camera's entry in the vehicle file (`sensors.camera`): what the sensor is and
//! where it sits, independent of what it looks at.

use super::CameraError;
use super::projection::Intrinsics;
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::sensor_msgs::{CameraInfo, Image, RegionOfInterest};
use auv_msgs::std_msgs::Header;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Deserialize;

/// The only pixel encoding rendered (what the reward's Hough pipeline and the policy
/// consume).
pub const ENCODING_RGB8: &str = "rgb8";

/// A camera as described in the vehicle file. Every key is optional; the defaults
/// are a Girona 500 style down-forward camera.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Image width, px (default 320).
    pub width: u32,
    /// Image height, px (default 240).
    pub height: u32,
    /// Pixel encoding; only `rgb8` (the default) is supported.
    pub encoding: String,
    /// Horizontal field of view, degrees (default 70); square pixels, so the vertical
    /// field follows from the aspect ratio.
    pub horizontal_fov_deg: f64,
    /// Optical centre in body FRD (x forward, y starboard, z down), m
    /// (default [0.6, 0.0, 0.3]: under the bow).
    pub position_m: [f64; 3],
    /// Optical axis below the body's forward axis, degrees (default 45: down-forward;
    /// 90 looks straight down).
    pub pitch_down_deg: f64,
    /// Frame rate, Hz (default 10, the paper's control rate).
    pub rate_hz: f64,
    /// Standard deviation of the additive Gaussian sensor noise, in 8-bit digital
    /// numbers (0-255 scale) (default 2.0; 0 switches it off).
    pub noise_std_dn: f64,
    /// Gaussian blur (optics, focus) sigma, px (default 0.7; 0 switches it off).
    pub blur_sigma_px: f64,
    /// Display gamma of the output encoding (default 2.2, sRGB-like; 1 is linear).
    pub gamma: f64,
}

impl Default for CameraConfig {
    fn default() -> CameraConfig {
        CameraConfig {
            width: 320,
            height: 240,
            encoding: ENCODING_RGB8.to_owned(),
            horizontal_fov_deg: 70.0,
            position_m: [0.6, 0.0, 0.3],
            pitch_down_deg: 45.0,
            rate_hz: 10.0,
            noise_std_dn: 2.0,
            blur_sigma_px: 0.7,
            gamma: 2.2,
        }
    }
}

fn field(name: &str) -> String {
    format!("sensors.camera.{name}")
}

impl CameraConfig {
    /// Parses and validates a `sensors.camera` value; null (absent) gives the
    /// defaults.
    pub fn from_yaml(value: &serde_yaml_ng::Value) -> Result<CameraConfig, CameraError> {
        let config = if value.is_null() {
            CameraConfig::default()
        } else {
            serde_yaml_ng::from_value(value.clone()).map_err(|source| CameraError::Parse {
                section: "sensors.camera",
                source,
            })?
        };
        config.validate()?;
        Ok(config)
    }

    /// The `camera` entry of a vehicle's `sensors` mapping, defaults when absent.
    pub fn from_sensors(sensors: &serde_yaml_ng::Mapping) -> Result<CameraConfig, CameraError> {
        CameraConfig::from_yaml(sensors.get("camera").unwrap_or(&serde_yaml_ng::Value::Null))
    }

    /// Checks every value against its range; the error names the key.
    pub fn validate(&self) -> Result<(), CameraError> {
        let bad = |name: &str, reason: String| Err(CameraError::invalid(field(name), reason));
        if self.encoding != ENCODING_RGB8 {
            return bad(
                "encoding",
                format!("only {ENCODING_RGB8} is supported, got {:?}", self.encoding),
            );
        }
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !(8..=4096).contains(&v) {
                return bad(name, format!("must be in [8, 4096] px, got {v}"));
            }
        }
        let ranges: [(&str, f64, f64, f64); 6] = [
            ("horizontal_fov_deg", self.horizontal_fov_deg, 1.0, 170.0),
            ("pitch_down_deg", self.pitch_down_deg, -90.0, 90.0),
            ("rate_hz", self.rate_hz, 1e-3, 1000.0),
            ("noise_std_dn", self.noise_std_dn, 0.0, 100.0),
            ("blur_sigma_px", self.blur_sigma_px, 0.0, 5.0),
            ("gamma", self.gamma, 0.2, 5.0),
        ];
        for (name, v, lo, hi) in ranges {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(name, format!("must be in [{lo}, {hi}], got {v}"));
            }
        }
        if !self.position_m.iter().all(|v| v.is_finite()) {
            return bad(
                "position_m",
                format!("must be finite, got {:?}", self.position_m),
            );
        }
        Ok(())
    }

    /// Pinhole intrinsics: fx = fy from the horizontal field of view, principal point
    /// at the image centre.
    pub fn intrinsics(&self) -> Intrinsics {
        Intrinsics::from_fov(self.width, self.height, self.horizontal_fov_deg)
    }

    /// The calibration message of the lens `k` (plumb_bob, no distortion; the
    /// renderer's [`super::Renderer::intrinsics`], which the appearance's `fov_scale`
    /// may change). K and P use the ROS / OpenCV pixel convention (pixel centres at
    /// integer coordinates), so the principal point is ((width - 1) / 2,
    /// (height - 1) / 2).
    pub fn camera_info(&self, k: &Intrinsics, stamp: Time, frame_id: &str) -> CameraInfo {
        let (fx, fy) = (k.fx_px, k.fy_px);
        let (cx, cy) = (k.cx_px - 0.5, k.cy_px - 0.5);
        CameraInfo {
            header: Header::new(stamp, frame_id),
            height: self.height,
            width: self.width,
            distortion_model: "plumb_bob".to_owned(),
            d: vec![0.0; 5],
            k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            binning_x: 0,
            binning_y: 0,
            roi: RegionOfInterest::default(),
        }
    }

    /// Wraps rendered pixels (from [`super::Renderer::render`]) as an `Image`.
    pub fn image(&self, stamp: Time, frame_id: &str, data: Vec<u8>) -> Image {
        Image {
            header: Header::new(stamp, frame_id),
            height: self.height,
            width: self.width,
            encoding: ENCODING_RGB8.to_owned(),
            is_bigendian: 0,
            step: self.width * 3,
            data,
        }
    }

    /// The mount in body FLU (what a static transform base_link -> camera_optical
    /// carries): the optical centre, m, and the rotation taking optical-frame
    /// coordinates to body FLU.
    pub fn mount_in_body_flu(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let (position, rotation) = super::projection::mount(self, &Default::default());
        (position, UnitQuaternion::from_rotation_matrix(&rotation))
    }

    /// Frame period, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<CameraConfig, CameraError> {
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
        CameraConfig::from_yaml(&value)
    }

    fn invalid_field(text: &str) -> String {
        match parse(text) {
            Err(CameraError::Invalid { field, .. }) => field,
            other => panic!("expected Invalid, got {other:?}"),
        }
    }

    #[test]
    fn defaults_and_overrides() {
        let c = parse("{}").expect("defaults");
        assert_eq!(c, CameraConfig::default());
        assert_eq!(
            CameraConfig::from_yaml(&serde_yaml_ng::Value::Null).expect("null"),
            c
        );
        let c = parse("width: 84\nheight: 84\npitch_down_deg: 90\nposition_m: [0.5, 0, 0.4]")
            .expect("overrides");
        assert_eq!((c.width, c.height, c.pitch_down_deg), (84, 84, 90.0));
        assert_eq!(c.position_m, [0.5, 0.0, 0.4]);
        assert_eq!(c.period_ns(), 100_000_000);
    }

    #[test]
    fn errors_name_the_field() {
        assert_eq!(invalid_field("encoding: mono8"), "sensors.camera.encoding");
        assert_eq!(invalid_field("width: 0"), "sensors.camera.width");
        assert_eq!(invalid_field("height: 10000"), "sensors.camera.height");
        assert_eq!(
            invalid_field("horizontal_fov_deg: 180"),
            "sensors.camera.horizontal_fov_deg"
        );
        assert_eq!(invalid_field("rate_hz: 0"), "sensors.camera.rate_hz");
        assert_eq!(
            invalid_field("noise_std_dn: -1"),
            "sensors.camera.noise_std_dn"
        );
        assert_eq!(
            invalid_field("blur_sigma_px: .nan"),
            "sensors.camera.blur_sigma_px"
        );
        assert_eq!(
            invalid_field("position_m: [0, .inf, 0]"),
            "sensors.camera.position_m"
        );
        let e = parse("widht: 320").expect_err("unknown key");
        assert!(matches!(e, CameraError::Parse { .. }), "{e:?}");
        assert!(e.to_string().contains("widht"), "{e}");
        let e = parse("encoding: bgr8").expect_err("encoding");
        assert!(e.to_string().contains("only rgb8"), "{e}");
    }

    #[test]
    fn sensors_mapping_lookup() {
        let m: serde_yaml_ng::Mapping =
            serde_yaml_ng::from_str("sonar: {}\ncamera: {width: 64, height: 48}").expect("yaml");
        let c = CameraConfig::from_sensors(&m).expect("camera");
        assert_eq!((c.width, c.height), (64, 48));
        let c = CameraConfig::from_sensors(&serde_yaml_ng::Mapping::new()).expect("absent");
        assert_eq!(c, CameraConfig::default());
    }

    #[test]
    fn camera_info_is_plumb_bob_pinhole() {
        let c = CameraConfig::default();
        let stamp = Time { sec: 3, nanosec: 5 };
        let info = c.camera_info(&c.intrinsics(), stamp, "girona500/camera_optical");
        let fx = 160.0 / (35.0f64).to_radians().tan();
        assert_eq!(info.distortion_model, "plumb_bob");
        assert_eq!(info.d, vec![0.0; 5]);
        assert!((info.k[0] - fx).abs() < 1e-9 && (info.k[4] - fx).abs() < 1e-9);
        assert_eq!((info.k[2], info.k[5], info.k[8]), (159.5, 119.5, 1.0));
        assert_eq!(info.p[0], info.k[0]);
        assert_eq!(info.p[2], info.k[2]);
        assert_eq!(info.p[3], 0.0);
        assert_eq!(info.r, [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!((info.width, info.height), (320, 240));
        assert_eq!(info.header.frame_id, "girona500/camera_optical");
        let (p, q) = c.mount_in_body_flu();
        assert!((p - Vector3::new(0.6, 0.0, -0.3)).norm() < 1e-12);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q * Vector3::z() - Vector3::new(h, 0.0, -h)).norm() < 1e-12);
        let img = c.image(Time::default(), "cam", vec![0; 320 * 240 * 3]);
        assert_eq!((img.step, img.encoding.as_str()), (960, "rgb8"));
    }
}
