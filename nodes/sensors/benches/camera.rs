//! Camera frames per second on one core, every effect on (attenuation, backscatter,
//! cast, down-welling light and lamp, pipe shadow, textured seabed, marine snow,
//! blur, noise), at the policy's 84x84, the default 320x240 and 640x480, plus the
//! default look at 320x240, that look with issue 27's pipe surface, sand ripples and
//! vignetting, and through a degraded camera link (resolution, chroma, JPEG).
//! Target: 1,000 frames/s at 320x240.

use auv_sensors::camera::{
    Appearance, BandsLook, CameraConfig, Chroma, Degradation, GrowthLook, Renderer,
};
use auv_sim::scenario::PipeSpec;
use auv_sim::world::PipelineField;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{UnitQuaternion, Vector3};
use std::hint::black_box;

fn field() -> PipelineField {
    PipelineField {
        seabed_depth_m: 8.0,
        pipe: PipeSpec {
            points_m: vec![[0.0, 0.0], [30.0, 0.0], [55.0, 43.3]],
            diameter_m: 0.6,
            color_rgb: [0.85, 0.55, 0.1],
            burial_fraction: 0.25,
        },
    }
}

/// Benchmarks rendering `appearance` through `config` as `name`; an invalid
/// configuration is reported and skipped.
fn bench_look(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    config: &CameraConfig,
    appearance: &Appearance,
) {
    let field = field();
    let position = Vector3::new(5.0, 0.8, -5.0);
    let attitude = UnitQuaternion::from_euler_angles(0.02, -0.03, 0.2);
    let Ok(mut renderer) = Renderer::new(config, appearance) else {
        eprintln!("invalid benchmark configuration {name}");
        return;
    };
    let mut image = Vec::new();
    let mut seed = 0u64;
    group.bench_function(name, |b| {
        b.iter(|| {
            seed += 1;
            black_box(renderer.render(&field, position, attitude, seed, &mut image));
        })
    });
}

fn render(c: &mut Criterion) {
    let mut appearance = Appearance::default();
    appearance.light.lamp_intensity = 1.0;
    appearance.marine_snow.density_per_m3 = 10.0;
    let mut group = c.benchmark_group("camera_render");
    group.throughput(Throughput::Elements(1));
    for (width, height) in [(84, 84), (320, 240), (640, 480)] {
        let config = CameraConfig {
            width,
            height,
            ..CameraConfig::default()
        };
        bench_look(
            &mut group,
            &format!("{width}x{height}"),
            &config,
            &appearance,
        );
    }
    // The scenario defaults (no lamp, light snow) for comparison.
    let config = CameraConfig::default();
    bench_look(
        &mut group,
        "320x240 default look",
        &config,
        &Appearance::default(),
    );
    // What pipeline_looks adds (issue 27): a jointed pipe with growth, rippled sand,
    // vignetting, on top of the default look.
    let mut looks = Appearance::default();
    looks.pipe.surface.joints = BandsLook {
        spacing_m: 12.2,
        width_m: 0.6,
        color_rgb: [0.26, 0.25, 0.23],
    };
    looks.pipe.surface.growth = GrowthLook {
        coverage: 0.5,
        ..GrowthLook::default()
    };
    looks.seabed.ripple_wavelength_m = 0.4;
    looks.vignetting = 0.3;
    let name = "320x240 pipe surface, ripples, vignetting";
    bench_look(&mut group, name, &config, &looks);
    // The camera link's degradation on the default look, each part alone and all
    // together: a half-resolution camera, 4:2:0 chroma, JPEG at quality 50.
    let links = [
        ("half resolution", 0.5, Chroma::Full, 0),
        ("4:2:0", 1.0, Chroma::Quarter, 0),
        ("JPEG 50", 1.0, Chroma::Full, 50),
        ("half resolution, 4:2:0, JPEG 50", 0.5, Chroma::Quarter, 50),
    ];
    for (what, resolution_scale, chroma_subsampling, jpeg_quality) in links {
        let link = Appearance {
            degradation: Degradation {
                resolution_scale,
                chroma_subsampling,
                jpeg_quality,
            },
            ..Appearance::default()
        };
        let name = format!("320x240 default look, {what}");
        bench_look(&mut group, &name, &config, &link);
    }
    group.finish();
}

fn set_appearance(c: &mut Criterion) {
    let config = CameraConfig::default();
    let base = Appearance::default();
    let Ok(mut renderer) = Renderer::new(&config, &base) else {
        return;
    };
    let mut seed = 0u64;
    c.bench_function("camera_set_appearance (per episode)", |b| {
        b.iter(|| {
            seed += 1;
            black_box(renderer.set_appearance(&base.for_episode(seed)).is_ok())
        })
    });
}

criterion_group!(benches, render, set_appearance);
criterion_main!(benches);
