//! Renders the README's camera frames: the pipeline_straight start in clear and in
//! turbid water, pipeline_bend (half buried) at its bend, and one domain-randomised
//! episode, as 320x240 PNGs; and `camera_gallery.png`, 16 episodes of what pipeline
//! training draws (pipeline_generated's own `appearance.randomize`, from training's
//! start spread) at half size in a 4x4 grid; `camera_gallery_looks.png` and
//! `camera_gallery_heldout.png`, the same of pipeline_looks (the pipes of every look
//! the camera policy trains on) and of its held-out family. Writes to `docs/images/`
//! of the workspace.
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

fn write_png(path: &Path, (width, height): (u32, u32), rgb: &[u8]) -> Result<(), Box<dyn Error>> {
    let mut encoder = png::Encoder::new(BufWriter::new(File::create(path)?), width, height);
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
    write_png(&path, (camera.width, camera.height), &rgb)?;
    println!(
        "{}: pipe visible {}, centre line rho {:.1} px theta {:.1} deg",
        path.display(),
        truth.visible,
        truth.rho_px,
        truth.theta_rad.to_degrees()
    );
    Ok(())
}

/// 16 episodes' looks of `look` (seeds 0-15) from poses across training's start spread
/// (1 m either side of the pipe, 0.3 rad either way), each halved (2x2 means) and
/// tiled 4x4 into `file`.
fn gallery(
    out_dir: &Path,
    file: &str,
    field: &PipelineField,
    camera: &CameraConfig,
    look: &Appearance,
) -> Result<(), Box<dyn Error>> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let (tw, th) = (w / 2, h / 2);
    let mut grid = vec![0u8; 16 * tw * th * 3];
    let mut rgb = Vec::new();
    for seed in 0..16u64 {
        let episode = look.for_episode(seed);
        let mut renderer = Renderer::new(camera, &episode)?;
        let k = seed as f64;
        let (y, yaw) = (1.0 + (k * 1.7).cos(), 0.3 * (k * 2.3).sin());
        let attitude = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        renderer.render(field, Vector3::new(5.0, y, -5.0), attitude, 1, &mut rgb);
        let (gx, gy) = (seed as usize % 4 * tw, seed as usize / 4 * th);
        for ty in 0..th {
            for tx in 0..tw {
                for c in 0..3 {
                    let at = |dx: usize, dy: usize| {
                        u32::from(rgb[((2 * ty + dy) * w + 2 * tx + dx) * 3 + c])
                    };
                    let mean = (at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1) + 2) / 4;
                    grid[((gy + ty) * 4 * tw + gx + tx) * 3 + c] = mean as u8;
                }
            }
        }
    }
    let path = out_dir.join(file);
    write_png(&path, (4 * tw as u32, 4 * th as u32), &grid)?;
    println!("{}: 16 randomised episodes", path.display());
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

    let (generated, camera_generated, training_look) = load(&root, "pipeline_generated")?;
    gallery(
        &out_dir,
        "camera_gallery.png",
        &generated,
        &camera_generated,
        &training_look,
    )?;
    // The camera policy's looks (issue 27): what it trains on, and the family held
    // out from training.
    for (scenario, file) in [
        ("pipeline_looks", "camera_gallery_looks.png"),
        ("pipeline_looks_heldout", "camera_gallery_heldout.png"),
    ] {
        let (field, camera, look) = load(&root, scenario)?;
        gallery(&out_dir, file, &field, &camera, &look)?;
    }
    Ok(())
}
