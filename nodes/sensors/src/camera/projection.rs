//! Pinhole intrinsics and the camera's pose: where the optical frame is in the world
//! for a vehicle pose, and how points project into the image.
//!
//! Image coordinates here have their origin at the top-left corner of the top-left
//! pixel, x right, y down, so pixel (i, j) covers [i, i+1) x [j, j+1) and its centre
//! is (i + 0.5, j + 0.5). This is the convention of [`super::GroundTruth`]; ROS
//! `CameraInfo` puts pixel centres at integers instead (see
//! [`super::CameraConfig::camera_info`]).

use super::{CameraConfig, MountError};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector2, Vector3};

/// Pinhole intrinsics in corner-origin pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    /// Principal point, corner-origin px (the image centre).
    pub cx_px: f64,
    pub cy_px: f64,
}

impl Intrinsics {
    /// Square pixels, focal length from the horizontal field of view, principal point
    /// at the image centre.
    pub fn from_fov(width: u32, height: u32, horizontal_fov_deg: f64) -> Intrinsics {
        let fx = 0.5 * f64::from(width) / (0.5 * horizontal_fov_deg.to_radians()).tan();
        Intrinsics {
            width,
            height,
            fx_px: fx,
            fy_px: fx,
            cx_px: 0.5 * f64::from(width),
            cy_px: 0.5 * f64::from(height),
        }
    }

    /// The image point of an optical-frame point, None behind the camera.
    pub fn project(&self, p_optical: &Vector3<f64>) -> Option<Vector2<f64>> {
        (p_optical.z > 1e-9).then(|| {
            Vector2::new(
                self.cx_px + self.fx_px * p_optical.x / p_optical.z,
                self.cy_px + self.fy_px * p_optical.y / p_optical.z,
            )
        })
    }

    /// The optical-frame ray (z = 1) through an image point.
    pub fn ray(&self, u_px: f64, v_px: f64) -> Vector3<f64> {
        Vector3::new(
            (u_px - self.cx_px) / self.fx_px,
            (v_px - self.cy_px) / self.fy_px,
            1.0,
        )
    }
}

/// The optical frame (`camera_optical`: z forward, x right, y down) in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Optical centre, world ENU, m.
    pub origin_enu: Vector3<f64>,
    /// Rotation taking optical-frame coordinates to world ENU.
    pub world_from_optical: Rotation3<f64>,
}

impl CameraPose {
    /// The camera of `config`, tilted off its mount by `error`, on a vehicle at
    /// `position_enu` with attitude `attitude` (body FLU -> world ENU).
    pub fn new(
        config: &CameraConfig,
        error: &MountError,
        position_enu: Vector3<f64>,
        attitude: UnitQuaternion<f64>,
    ) -> CameraPose {
        let (mount_flu, body_from_optical) = mount(config, error);
        CameraPose {
            origin_enu: position_enu + attitude.transform_vector(&mount_flu),
            world_from_optical: attitude.to_rotation_matrix() * body_from_optical,
        }
    }

    /// A world point in the optical frame.
    pub fn to_optical(&self, p_enu: &Vector3<f64>) -> Vector3<f64> {
        self.world_from_optical
            .inverse_transform_vector(&(p_enu - self.origin_enu))
    }
}

/// The camera mount in body FLU: the optical centre, and the rotation taking optical
/// coordinates to body FLU (what a static transform base_link -> camera_optical
/// carries). The optical axis is body forward pitched down by `pitch_down_deg`,
/// image right is body starboard; `error` tilts it further (none for the nominal
/// mount).
pub(super) fn mount(config: &CameraConfig, error: &MountError) -> (Vector3<f64>, Rotation3<f64>) {
    let [x, y, z] = config.position_m;
    let (s, c) = (config.pitch_down_deg + error.pitch_deg)
        .to_radians()
        .sin_cos();
    let x_opt = Vector3::new(0.0, -1.0, 0.0);
    let y_opt = Vector3::new(-s, 0.0, -c);
    let z_opt = Vector3::new(c, 0.0, -s);
    let m = Matrix3::from_columns(&[x_opt, y_opt, z_opt]);
    let mut body_from_optical = Rotation3::from_matrix_unchecked(m);
    if error.roll_deg != 0.0 {
        body_from_optical *=
            Rotation3::from_axis_angle(&Vector3::z_axis(), error.roll_deg.to_radians());
    }
    (Vector3::new(x, -y, -z), body_from_optical)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mount_axes_follow_rep103_optical() {
        let config = CameraConfig::default();
        let (p, r) = mount(&config, &MountError::default());
        assert_eq!(p, Vector3::new(0.6, 0.0, -0.3));
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        assert!((r.matrix() * r.matrix().transpose() - Matrix3::identity()).norm() < 1e-12);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // Looking forward and down, image right is starboard (-y in FLU).
        assert!((r * Vector3::z() - Vector3::new(h, 0.0, -h)).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn straight_down_camera_sees_forward_at_image_top() {
        let config = CameraConfig {
            pitch_down_deg: 90.0,
            position_m: [0.0; 3],
            ..CameraConfig::default()
        };
        // Facing east at 2 m above the origin: a point 1 m east and 2 m below is at
        // the top of the centre column.
        let pose = CameraPose::new(
            &config,
            &MountError::default(),
            Vector3::new(0.0, 0.0, 2.0),
            UnitQuaternion::identity(),
        );
        let k = config.intrinsics();
        let uv = k
            .project(&pose.to_optical(&Vector3::new(1.0, 0.0, 0.0)))
            .expect("in front");
        assert!((uv.x - k.cx_px).abs() < 1e-9);
        assert!((uv.y - (k.cy_px - 0.5 * k.fy_px)).abs() < 1e-9);
        let back = k.ray(uv.x, uv.y);
        assert!((back - Vector3::new(0.0, -0.5, 1.0)).norm() < 1e-12);
    }

    /// A pitch error is the same as a steeper mount; a roll turns the camera
    /// clockwise about its axis, so the scene turns anticlockwise in the image.
    #[test]
    fn a_mount_error_pitches_and_rolls_the_optical_frame() {
        let config = CameraConfig::default();
        let pitched = MountError {
            pitch_deg: 10.0,
            roll_deg: 0.0,
        };
        let steeper = CameraConfig {
            pitch_down_deg: config.pitch_down_deg + 10.0,
            ..config.clone()
        };
        assert_eq!(
            mount(&config, &pitched),
            mount(&steeper, &MountError::default())
        );
        let down = CameraConfig {
            pitch_down_deg: 90.0,
            position_m: [0.0; 3],
            ..CameraConfig::default()
        };
        let rolled = MountError {
            pitch_deg: 0.0,
            roll_deg: 90.0,
        };
        let pose = CameraPose::new(
            &down,
            &rolled,
            Vector3::new(0.0, 0.0, 2.0),
            UnitQuaternion::identity(),
        );
        // The point ahead, at the top of the image without the roll, is at its left.
        let p = pose.to_optical(&Vector3::new(1.0, 0.0, 0.0));
        assert!((p - Vector3::new(-1.0, 0.0, 2.0)).norm() < 1e-12, "{p}");
    }
}
