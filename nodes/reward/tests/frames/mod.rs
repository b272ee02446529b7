// Shared by the accuracy test, the OpenCV test and the benchmark; each reads only
// part of a frame.
#![allow(dead_code)]

//! Rendered camera frames with the camera's ground-truth centre line, for the
//! accuracy tests and the benchmark: random poses over the shipped pipeline fields,
//! the S-curve scenario's randomised looks, and a chosen turbidity.

use auv_sensors::camera::{Appearance, CameraConfig, GroundTruth, Renderer};
use auv_sim::Scenario;
use auv_sim::world::{PipelineField, World};
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use std::path::Path;

/// One rendered frame.
pub struct Frame {
    pub name: String,
    pub width: usize,
    pub height: usize,
    /// rgb8, row-major.
    pub rgb: Vec<u8>,
    pub truth: GroundTruth,
    pub turbidity: f64,
}

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn field(name: &str) -> PipelineField {
    let scenario = Scenario::load(&root().join(format!("scenarios/{name}.yaml"))).expect(name);
    match World::for_episode(&scenario.spec.world, 0)
        .expect(name)
        .world
    {
        World::Pipeline(field) => field,
        _ => panic!("{name} is not a pipeline scenario"),
    }
}

/// The S-curve scenario's randomised appearance with its turbidity range pinned.
fn looks(turbidity: f64) -> Appearance {
    let scenario = Scenario::load(&root().join("scenarios/pipeline_s_curve.yaml")).unwrap();
    let mut a = Appearance::from_mapping(&scenario.spec.appearance).unwrap();
    a.randomize.turbidity_scale = [turbidity, turbidity];
    a
}

/// A point and direction along the pipe at fraction `f` of its length.
fn along(field: &PipelineField, f: f64) -> (Vector2<f64>, f64) {
    let pts: Vec<Vector2<f64>> = field
        .pipe
        .points_m
        .iter()
        .map(|p| Vector2::from(*p))
        .collect();
    let target = f * field.length_m();
    let mut walked = 0.0;
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        if walked + d.norm() >= target {
            let p = w[0] + d * ((target - walked) / d.norm());
            return (p, d.y.atan2(d.x));
        }
        walked += d.norm();
    }
    let d = pts[pts.len() - 1] - pts[pts.len() - 2];
    (pts[pts.len() - 1], d.y.atan2(d.x))
}

/// `count` frames of `width` x `height` at each turbidity level, seeded. Poses: a
/// point along one of the shipped pipes, up to `max_offset_m` to the side, 1.5-4 m up,
/// heading within 40 deg of the pipe's, roll and pitch within 5 deg.
pub fn render(
    width: u32,
    height: u32,
    count: usize,
    turbidities: &[f64],
    max_offset_m: f64,
    seed: u64,
) -> Vec<Frame> {
    let fields: Vec<PipelineField> = ["pipeline_straight", "pipeline_bend", "pipeline_s_curve"]
        .iter()
        .map(|n| field(n))
        .collect();
    let camera = CameraConfig {
        width,
        height,
        ..Default::default()
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut frames = Vec::new();
    for &turbidity in turbidities {
        let base = looks(turbidity);
        for k in 0..count {
            let field = &fields[k % fields.len()];
            let appearance = base.for_episode(rng.random());
            let mut renderer = Renderer::new(&camera, &appearance).unwrap();
            let (p, heading) = along(field, rng.random_range(0.05..0.95));
            let side = Vector2::new(-heading.sin(), heading.cos());
            let xy = p + side * rng.random_range(-max_offset_m..=max_offset_m);
            let altitude = rng.random_range(1.5..4.0);
            let yaw = heading + rng.random_range(-40f64..40.0).to_radians();
            let tilt = |rng: &mut rand_pcg::Pcg64Mcg| rng.random_range(-5f64..5.0).to_radians();
            let attitude = UnitQuaternion::from_euler_angles(tilt(&mut rng), tilt(&mut rng), yaw);
            let position = Vector3::new(xy.x, xy.y, -field.seabed_depth_m + altitude);
            let mut rgb = Vec::new();
            let truth = renderer.render(field, position, attitude, rng.random(), &mut rgb);
            frames.push(Frame {
                name: format!("{width}x{height}_t{turbidity:.1}_{k:03}"),
                width: width as usize,
                height: height as usize,
                rgb,
                truth,
                turbidity,
            });
        }
    }
    frames
}
