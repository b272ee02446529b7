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
    /// The appearance families it was drawn from (pipe, seabed, light), "-" where
    /// the scenario has none.
    pub families: [String; 3],
    pub width: usize,
    pub height: usize,
    /// rgb8, row-major.
    pub rgb: Vec<u8>,
    pub truth: GroundTruth,
    pub turbidity: f64,
    /// How far the pipe turns within [`BEND_REACH_M`] of the point the pose was
    /// placed by (the largest heading change either way), deg: near 0 on a straight
    /// stretch, where the truth's one segment is the whole pipe in view.
    pub turn_in_view_deg: f64,
}

/// Path length either side of a pose's point along the pipe that its camera sees at
/// the following poses' altitude, m.
pub const BEND_REACH_M: f64 = 8.0;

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

/// The largest heading change of the pipe within [`BEND_REACH_M`] of fraction `f` of
/// its length, deg.
fn turn_near(field: &PipelineField, f: f64) -> f64 {
    let length = field.length_m();
    let (_, heading) = along(field, f);
    (-8..=8)
        .map(|k| {
            let g = (f + f64::from(k) * BEND_REACH_M / 8.0 / length).clamp(0.0, 1.0);
            let d = (along(field, g).1 - heading).rem_euclid(2.0 * std::f64::consts::PI);
            d.min(2.0 * std::f64::consts::PI - d).to_degrees()
        })
        .fold(0.0, f64::max)
}

/// A pose over `field`: a point along the pipe (5-95 % of its length), up to
/// `max_offset_m` to the side, `altitude_m` up, heading within `max_yaw_deg` of the
/// pipe's, roll and pitch within 5 deg.
fn pose(
    rng: &mut rand_pcg::Pcg64Mcg,
    field: &PipelineField,
    max_offset_m: f64,
    altitude_m: std::ops::Range<f64>,
    max_yaw_deg: f64,
) -> (Vector3<f64>, UnitQuaternion<f64>, f64) {
    let f = rng.random_range(0.05..0.95);
    let (p, heading) = along(field, f);
    let side = Vector2::new(-heading.sin(), heading.cos());
    let xy = p + side * rng.random_range(-max_offset_m..=max_offset_m);
    let altitude = rng.random_range(altitude_m);
    let yaw = heading + rng.random_range(-max_yaw_deg..max_yaw_deg).to_radians();
    let tilt = |rng: &mut rand_pcg::Pcg64Mcg| rng.random_range(-5f64..5.0).to_radians();
    let attitude = UnitQuaternion::from_euler_angles(tilt(rng), tilt(rng), yaw);
    let position = Vector3::new(xy.x, xy.y, -field.seabed_depth_m + altitude);
    (position, attitude, turn_near(field, f))
}

/// `count` frames of a scenario's own episodes as its vehicle's camera sees them:
/// episode k (seeded `first_seed + k`) draws its pipe and its look as training
/// does, and one frame is rendered from a pose of a vehicle following the pipe
/// (up to 1 m to the side, 2.5-3.5 m up, heading within 30 deg of the pipe's).
pub fn render_scenario(name: &str, count: usize, first_seed: u64) -> Vec<Frame> {
    let scenario = Scenario::load(&root().join(format!("scenarios/{name}.yaml"))).expect(name);
    let camera = CameraConfig::from_sensors(&scenario.vehicle.sensors).expect("camera");
    let look = Appearance::from_mapping(&scenario.spec.appearance).expect("appearance");
    let mut renderer = Renderer::new(&camera, &look).expect("renderer");
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(first_seed);
    (0..count as u64)
        .map(|k| {
            let seed = first_seed + k;
            let World::Pipeline(field) = World::for_episode(&scenario.spec.world, seed)
                .expect(name)
                .world
            else {
                panic!("{name} is not a pipeline scenario")
            };
            renderer
                .set_appearance(&look.for_episode(seed))
                .expect("drawn look");
            let (position, attitude, turn) = pose(&mut rng, &field, 1.0, 2.5..3.5, 30.0);
            let mut rgb = Vec::new();
            let truth = renderer.render(&field, position, attitude, rng.random(), &mut rgb);
            Frame {
                name: format!("{name}_{seed}"),
                families: look.families(seed).map(|f| f.unwrap_or("-").to_owned()),
                width: camera.width as usize,
                height: camera.height as usize,
                rgb,
                truth,
                turbidity: 1.0,
                turn_in_view_deg: turn,
            }
        })
        .collect()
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
            let (position, attitude, turn) = pose(&mut rng, field, max_offset_m, 1.5..4.0, 40.0);
            let mut rgb = Vec::new();
            let truth = renderer.render(field, position, attitude, rng.random(), &mut rgb);
            frames.push(Frame {
                name: format!("{width}x{height}_t{turbidity:.1}_{k:03}"),
                families: Default::default(),
                width: width as usize,
                height: height as usize,
                rgb,
                truth,
                turbidity,
                turn_in_view_deg: turn,
            });
        }
    }
    frames
}
