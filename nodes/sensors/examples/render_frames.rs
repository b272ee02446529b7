//! Renders the README's camera frames: the pipeline_straight start in clear and in
//! turbid water, pipeline_bend (half buried) at its bend, and one domain-randomised
//! episode. Writes 320x240 PNGs to `docs/images/` of the workspace.
//!
//! `cargo run -p auv_sensors --example render_frames [WORKSPACE_ROOT]`

use auv_sensors::camera::{Appearance, CameraConfig, Renderer};
use auv_sim::Scenario;
use auv_sim::world::{PipelineField, World};
use nalgebra::{UnitQuaternion, Vector3};
use std::error::Error;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The scenario's pipeline field, camera and appearance.
fn load(
    root: &Path,
    name: &str,
) -> Result<(PipelineField, CameraConfig, Appearance), Box<dyn Error>> {
    let scenario = Scenario::load(&root.join("scenarios").join(format!("{name}.yaml")))?;
    let World::Pipeline(field) = World::for_episode(&scenario.spec.world, 0)?.world else {
        return Err(format!("{name} is not a pipeline scenario").into());
    };
    let camera = CameraConfig::from_sensors(&scenario.vehicle.sensors)?;
    let appearance = Appearance::from_mapping(&scenario.spec.appearance)?;
    Ok((field, camera, appearance))
}

fn write_png(path: &Path, camera: &CameraConfig, rgb: &[u8]) -> Result<(), Box<dyn Error>> {
    let mut encoder = png::Encoder::new(
        BufWriter::new(File::create(path)?),
        camera.width,
        camera.height,
    );
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::High);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

/// Renders one frame from (x, y, depth, ENU yaw) and writes it.
#[allow(clippy::too_many_arguments)]
fn frame(
    out_dir: &Path,
    file: &str,
    field: &PipelineField,
    camera: &CameraConfig,
    appearance: &Appearance,
    [x, y, depth_m]: [f64; 3],
    yaw_rad: f64,
) -> Result<(), Box<dyn Error>> {
    let mut renderer = Renderer::new(camera, appearance)?;
    let mut rgb = Vec::new();
    let attitude = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad);
    let truth = renderer.render(field, Vector3::new(x, y, -depth_m), attitude, 1, &mut rgb);
    let path = out_dir.join(file);
    write_png(&path, camera, &rgb)?;
    println!(
        "{}: pipe visible {}, centre line rho {:.1} px theta {:.1} deg",
        path.display(),
        truth.visible,
        truth.rho_px,
        truth.theta_rad.to_degrees()
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let root = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
    let out_dir = root.join("docs/images");
    std::fs::create_dir_all(&out_dir)?;

    let (straight, camera, clear) = load(&root, "pipeline_straight")?;
    // The scenario's start pose: 1 m north of the pipe, facing east, 5 m deep.
    let start = [2.0, 1.0, 5.0];
    frame(
        &out_dir,
        "camera_clear.png",
        &straight,
        &camera,
        &clear,
        start,
        0.0,
    )?;

    let mut turbid = clear.clone();
    turbid.water.attenuation_per_m = [0.9, 0.45, 0.40];
    turbid.backscatter.strength = 1.3;
    turbid.backscatter.color_rgb = [0.10, 0.26, 0.24];
    turbid.light.lamp_intensity = 1.5;
    turbid.marine_snow.density_per_m3 = 40.0;
    frame(
        &out_dir,
        "camera_turbid.png",
        &straight,
        &camera,
        &turbid,
        start,
        0.0,
    )?;

    let (bend, camera_bend, bend_look) = load(&root, "pipeline_bend")?;
    frame(
        &out_dir,
        "camera_bend_buried.png",
        &bend,
        &camera_bend,
        &bend_look,
        [26.5, -0.6, 5.0],
        0.35,
    )?;

    let mut randomised = clear.clone();
    let r = &mut randomised.randomize;
    r.turbidity_scale = [0.5, 2.5];
    r.attenuation_color_jitter = 0.3;
    r.backscatter_color_jitter = 0.4;
    r.color_cast_jitter = 0.1;
    r.light_scale = [0.5, 1.6];
    r.seabed_color_jitter = 0.4;
    r.texture_scale = [0.5, 2.0];
    r.texture_contrast_scale = [0.3, 1.6];
    r.snow_density_scale = [0.0, 5.0];
    r.pipe_color_jitter = 0.5;
    r.pipe_diameter_scale = [0.8, 1.25];
    let episode = randomised.for_episode(5);
    frame(
        &out_dir,
        "camera_randomised.png",
        &straight,
        &camera,
        &episode,
        start,
        -0.15,
    )?;
    Ok(())
}
