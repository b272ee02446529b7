//! `reward_node extract IMAGE... [--json] [--debug-out DIR] [--set KEY=VALUE]...`:
//! the centre-line extraction on image files (PNG, JPEG), for people tuning thresholds. Prints per
//! image whether a line was found, its Hough form, d_c and the eq. 7 reward at a
//! surge of 1 m/s; `--debug-out` writes the overlay next to each name.

use anyhow::{Context, Result, bail};
use auv_msgs::image::ImageView;
use auv_msgs::image_file;
use auv_reward::reward::pipeline::PipelineReward;
use auv_reward::{Extraction, Extractor, RewardConfig, overlay};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

const USAGE: &str = "usage: reward_node extract IMAGE... (PNG or JPEG) [--json] [--debug-out DIR] [--surge M_PER_S] [--set extractor.KEY=VALUE]...";

struct Args {
    images: Vec<PathBuf>,
    json: bool,
    debug_out: Option<PathBuf>,
    surge_m_s: f64,
    config: RewardConfig,
}

fn parse(args: &[String]) -> Result<Args> {
    let mut a = Args {
        images: Vec::new(),
        json: false,
        debug_out: None,
        surge_m_s: 1.0,
        config: RewardConfig::default(),
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .with_context(|| format!("{flag} needs a value\n{USAGE}"))
        };
        match arg.as_str() {
            "--json" => a.json = true,
            "--debug-out" => a.debug_out = Some(PathBuf::from(value("--debug-out")?)),
            "--surge" => {
                let v = value("--surge")?;
                a.surge_m_s = v
                    .parse()
                    .ok()
                    .filter(|u: &f64| u.is_finite())
                    .with_context(|| format!("--surge {v:?} is not a finite number"))?;
            }
            "--set" => {
                let v = value("--set")?;
                let (key, text) = v
                    .split_once('=')
                    .with_context(|| format!("--set {v:?}: expected KEY=VALUE"))?;
                let parsed: serde_yaml_ng::Value = serde_yaml_ng::from_str(text)
                    .with_context(|| format!("--set {key}: {text:?} is not a value"))?;
                a.config.set(key, parsed)?;
            }
            "-h" | "--help" => {
                println!("{USAGE}\n\nsettings (--set) and their defaults:");
                for (key, default) in RewardConfig::keys() {
                    let default = serde_yaml_ng::to_string(&default).unwrap_or_default();
                    println!("  {key:<36} {}", default.trim());
                }
                std::process::exit(0);
            }
            flag if flag.starts_with("--") => bail!("unknown option {flag}\n{USAGE}"),
            image => a.images.push(PathBuf::from(image)),
        }
    }
    if a.images.is_empty() {
        bail!("no images given\n{USAGE}");
    }
    a.config.validate()?;
    Ok(a)
}

fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<()> {
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

pub fn run(args: &[String]) -> Result<()> {
    let args = parse(args)?;
    if let Some(dir) = &args.debug_out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut extractor = Extractor::new(args.config.extractor.clone())?;
    let mut out = Extraction::default();
    let mut results = Vec::new();
    let mut failures = 0;
    for path in &args.images {
        let outcome = (|| -> Result<serde_json::Value> {
            let image = image_file::read(path)?;
            let (w, h) = (image.width, image.height);
            let view = ImageView::of(&image).with_context(|| path.display().to_string())?;
            extractor.extract(&view, &mut out);
            let mut reward = PipelineReward::new(args.config.pipeline.clone())?;
            let r = reward.step(&out.centre, out.width, out.height, args.surge_m_s)?;
            if let Some(dir) = &args.debug_out {
                let mut rgb = Vec::new();
                overlay::draw(extractor.grey(), &out, &mut rgb);
                let name = path
                    .file_stem()
                    .map(|s| s.to_string_lossy())
                    .unwrap_or_default();
                write_png(&dir.join(format!("{name}_debug.png")), &rgb, w, h)?;
            }
            let c = &out.centre;
            Ok(serde_json::json!({
                "image": path.display().to_string(),
                "width": w, "height": h,
                "detected": c.detected,
                "rho_px": c.rho, "theta_rad": c.theta,
                "heading_deg": c.heading.to_degrees(),
                "distance_to_center_px": c.distance_to_centre,
                "num_lines": c.num_lines, "edge_spread_px": c.spread,
                "reward": r.terms.total,
                "extract_us": out.times.total().as_secs_f64() * 1e6,
            }))
        })();
        match outcome {
            Ok(v) => results.push(v),
            Err(e) => {
                failures += 1;
                eprintln!("reward_node extract: {e:#}");
            }
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    } else {
        println!(
            "{:<40} {:>8} {:>9} {:>9} {:>9} {:>6} {:>8}",
            "image", "detected", "rho px", "theta deg", "d_c px", "lines", "reward"
        );
        for r in &results {
            println!(
                "{:<40} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>6} {:>8.3}",
                r["image"].as_str().unwrap_or(""),
                r["detected"],
                r["rho_px"].as_f64().unwrap_or(0.0),
                r["theta_rad"].as_f64().unwrap_or(0.0).to_degrees(),
                r["distance_to_center_px"].as_f64().unwrap_or(0.0),
                r["num_lines"],
                r["reward"].as_f64().unwrap_or(0.0),
            );
        }
    }
    if failures > 0 {
        bail!(
            "{failures} of {} images could not be read",
            args.images.len()
        );
    }
    Ok(())
}
