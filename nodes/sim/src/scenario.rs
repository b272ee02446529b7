//! Scenario files (YAML): which vehicle, which world, where the episode starts, the
//! current, the step sizes and the episode limits. Loaded the same way by girona_sim,
//! the sensor nodes and the trainer. Positions are world ENU (x east, y north) in
//! metres, depths positive down, headings ENU yaw (counter-clockwise from east).

use crate::SimError;
use crate::current::CurrentSpec;
use crate::geometry::Obstacle;
use crate::maze::MazeGenConfig;
use crate::navigation::{NavigationConfig, NavigationNoise};
use crate::perturb::VehicleRandomization;
use crate::vehicle::Vehicle;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Where an episode starts, before the seeded jitter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Start position (x, y), m; a generated maze supplies its own when absent.
    #[serde(default)]
    pub position_m: Option<[f64; 2]>,
    /// Start heading, ENU yaw, rad; a generated maze supplies its own when absent.
    #[serde(default)]
    pub heading_rad: Option<f64>,
    pub depth_m: f64,
    /// Uniform jitter of x and y per episode, +/- m.
    #[serde(default)]
    pub position_jitter_m: f64,
    /// Uniform jitter of the heading per episode, +/- rad.
    #[serde(default)]
    pub heading_jitter_rad: f64,
    /// Uniform jitter of the depth per episode, +/- m; the depth hold holds the
    /// jittered depth, so the episode flies at another altitude (a survey flown
    /// higher or lower, where the pipe looks narrower or wider).
    #[serde(default)]
    pub depth_jitter_m: f64,
}

/// The autopilot that holds depth on the heave thrusters, as the vehicle's own
/// controller does while a policy steers in the horizontal plane. While it is on,
/// it drives every thruster whose direction is mostly vertical and the setpoints for
/// those are ignored.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthHoldSpec {
    pub depth_m: f64,
    /// Vertical force per metre of depth error, N/m.
    #[serde(default = "default_depth_kp")]
    pub kp_n_per_m: f64,
    /// Vertical force per m/s of heave velocity, N/(m/s).
    #[serde(default = "default_depth_kd")]
    pub kd_n_per_m_s: f64,
}

fn default_depth_kp() -> f64 {
    200.0
}
fn default_depth_kd() -> f64 {
    300.0
}

/// The pipeline of a pipeline field, lying on the seabed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipeSpec {
    /// Centre-line polyline on the seabed (x, y), m; at least two points.
    pub points_m: Vec<[f64; 2]>,
    pub diameter_m: f64,
    /// Base colour, linear RGB in [0, 1].
    pub color_rgb: [f64; 3],
    /// Fraction of the diameter below the seabed, [0, 1).
    #[serde(default)]
    pub burial_fraction: f64,
}

/// What the vehicle moves in.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum WorldSpec {
    /// A fixed obstacle field with waypoints to visit in order.
    Maze {
        obstacles: Vec<Obstacle>,
        waypoints_m: Vec<[f64; 2]>,
        arrival_radius_m: f64,
    },
    /// A new seeded maze every episode.
    GeneratedMaze {
        generator: MazeGenConfig,
        arrival_radius_m: f64,
    },
    /// A seabed with a pipeline to follow; the episode is done past its end.
    Pipeline { seabed_depth_m: f64, pipe: PipeSpec },
    /// A new seeded pipeline every episode, from (0, 0) heading east.
    GeneratedPipeline {
        seabed_depth_m: f64,
        generator: crate::pipe_gen::PipeGenConfig,
    },
}

/// Episode limits.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSpec {
    /// Sim time after which the episode ends with TIMEOUT, s.
    pub timeout_s: f64,
}

/// A scenario file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    pub name: String,
    /// Vehicle file, relative to the scenario file.
    pub vehicle: PathBuf,
    /// RK4 step, s (a divisor of the control period).
    #[serde(default = "default_physics_step")]
    pub physics_step_s: f64,
    /// Control period, s (the paper's authors ran 10 Hz).
    #[serde(default = "default_control_period")]
    pub control_period_s: f64,
    pub start: StartSpec,
    #[serde(default)]
    pub current: CurrentSpec,
    #[serde(default)]
    pub depth_hold: Option<DepthHoldSpec>,
    /// Per-episode scaling of the vehicle's added mass, damping and thrusters.
    #[serde(default)]
    pub vehicle_randomization: VehicleRandomization,
    /// `vehicle` (the default): the vehicle file's DVL, AHRS and pressure models;
    /// `ideal`: the exact state.
    #[serde(default)]
    pub navigation_noise: NavigationNoise,
    pub episode: EpisodeSpec,
    pub world: WorldSpec,
    /// How the world looks to a camera (water attenuation, haze, light, marine snow,
    /// seabed texture, and their per-episode randomisation), typed and validated by
    /// auv_sensors.
    #[serde(default)]
    pub appearance: serde_yaml_ng::Mapping,
}

fn default_physics_step() -> f64 {
    0.01
}
fn default_control_period() -> f64 {
    0.1
}

/// A loaded, validated scenario with its vehicle.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub spec: ScenarioSpec,
    pub vehicle: Vehicle,
    /// Where it was loaded from (for messages), if from a file.
    pub path: Option<PathBuf>,
    pub physics_step_ns: u64,
    pub control_period_ns: u64,
    /// The vehicle's navigation sensor models.
    pub navigation: NavigationConfig,
}

fn to_ns(seconds: f64, what: &str) -> Result<u64, SimError> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds < 3600.0) {
        return Err(SimError::Scenario(format!(
            "{what} must be in (0, 3600) s, got {seconds}"
        )));
    }
    Ok((seconds * 1e9).round() as u64)
}

impl Scenario {
    /// Loads a scenario file and the vehicle file it names.
    pub fn load(path: &Path) -> Result<Scenario, SimError> {
        let spec: ScenarioSpec = crate::read_yaml(path)?;
        let vehicle_path = path.parent().unwrap_or(Path::new(".")).join(&spec.vehicle);
        let vehicle = Vehicle::load(&vehicle_path)?;
        let mut scenario = Scenario::new(spec, vehicle).map_err(|e| SimError::File {
            path: path.to_owned(),
            error: Box::new(e),
        })?;
        scenario.path = Some(path.to_owned());
        Ok(scenario)
    }

    /// Validates a scenario with an already loaded vehicle.
    pub fn new(spec: ScenarioSpec, vehicle: Vehicle) -> Result<Scenario, SimError> {
        let bad = |m: String| Err(SimError::Scenario(m));
        let physics_step_ns = to_ns(spec.physics_step_s, "physics_step_s")?;
        let control_period_ns = to_ns(spec.control_period_s, "control_period_s")?;
        if control_period_ns % physics_step_ns != 0 {
            return bad(format!(
                "control_period_s ({}) must be a whole number of physics_step_s ({})",
                spec.control_period_s, spec.physics_step_s
            ));
        }
        to_ns(spec.episode.timeout_s, "episode.timeout_s")?;
        spec.current.validate().map_err(SimError::Scenario)?;
        spec.vehicle_randomization
            .validate()
            .map_err(SimError::Scenario)?;
        let s = &spec.start;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let jitters = [s.position_jitter_m, s.heading_jitter_rad, s.depth_jitter_m];
        if !finite(&[s.depth_m])
            || !jitters.iter().all(|j| j.is_finite() && *j >= 0.0)
            || !finite(&s.position_m.unwrap_or_default())
            || !s.heading_rad.unwrap_or_default().is_finite()
        {
            return bad("start: finite values, jitters >= 0".into());
        }
        if let Some(d) = &spec.depth_hold
            && !(finite(&[d.depth_m, d.kp_n_per_m, d.kd_n_per_m_s])
                && d.kp_n_per_m >= 0.0
                && d.kd_n_per_m_s >= 0.0)
        {
            return bad("depth_hold: finite depth, gains >= 0".into());
        }
        let check_seabed = |seabed_depth_m: f64| -> Result<(), SimError> {
            if !(seabed_depth_m.is_finite() && seabed_depth_m > s.depth_m) {
                return Err(SimError::Scenario(
                    "world.seabed_depth_m must be below start.depth_m".into(),
                ));
            }
            if s.position_m.is_none() || s.heading_rad.is_none() {
                return Err(SimError::Scenario(
                    "start: a pipeline field needs position_m and heading_rad".into(),
                ));
            }
            Ok(())
        };
        match &spec.world {
            WorldSpec::Maze {
                obstacles,
                waypoints_m,
                arrival_radius_m,
            } => {
                for (i, o) in obstacles.iter().enumerate() {
                    o.validate()
                        .map_err(|e| SimError::Scenario(format!("world.obstacles[{i}]: {e}")))?;
                }
                if waypoints_m.is_empty() || !waypoints_m.iter().all(|w| finite(w)) {
                    return bad("world.waypoints_m: at least one finite waypoint".into());
                }
                if s.position_m.is_none() || s.heading_rad.is_none() {
                    return bad("start: a fixed maze needs position_m and heading_rad".into());
                }
                check_radius(*arrival_radius_m)?;
            }
            WorldSpec::GeneratedMaze {
                generator,
                arrival_radius_m,
            } => {
                generator
                    .validate()
                    .map_err(|e| SimError::Scenario(format!("world.generator: {e}")))?;
                check_radius(*arrival_radius_m)?;
            }
            WorldSpec::Pipeline {
                seabed_depth_m,
                pipe,
            } => {
                if pipe.points_m.len() < 2 || !pipe.points_m.iter().all(|p| finite(p)) {
                    return bad("world.pipe.points_m: at least two finite points".into());
                }
                if pipe.points_m.windows(2).any(|w| w[0] == w[1]) {
                    return bad("world.pipe.points_m: consecutive points must differ".into());
                }
                if !(pipe.diameter_m > 0.0
                    && pipe.diameter_m.is_finite()
                    && (0.0..1.0).contains(&pipe.burial_fraction)
                    && pipe.color_rgb.iter().all(|c| (0.0..=1.0).contains(c)))
                {
                    return bad(
                        "world.pipe: diameter_m > 0, burial_fraction in [0, 1), colour in [0, 1]"
                            .into(),
                    );
                }
                check_seabed(*seabed_depth_m)?;
            }
            WorldSpec::GeneratedPipeline {
                seabed_depth_m,
                generator,
            } => {
                generator
                    .validate()
                    .map_err(|e| SimError::Scenario(format!("world.generator: {e}")))?;
                check_seabed(*seabed_depth_m)?;
            }
        }
        let navigation = NavigationConfig::from_sensors(&vehicle.sensors, control_period_ns)?;
        Ok(Scenario {
            spec,
            vehicle,
            path: None,
            physics_step_ns,
            control_period_ns,
            navigation,
        })
    }

    /// Name for messages: the file if known, else the scenario's name.
    pub fn describe(&self) -> String {
        match &self.path {
            Some(p) => p.display().to_string(),
            None => self.spec.name.clone(),
        }
    }
}

fn check_radius(r: f64) -> Result<(), SimError> {
    if r.is_finite() && r > 0.0 {
        Ok(())
    } else {
        Err(SimError::Scenario(format!(
            "world.arrival_radius_m must be positive, got {r}"
        )))
    }
}
