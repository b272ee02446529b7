//! `policy_node decide --model M.onnx INPUT... [--warmup N] [--json]`: a camera
//! model's decisions on a user's own frames, before a dive. INPUT is a picture (PNG,
//! JPEG), a directory of them (in name order), or a bag (its camera/image_raw, in
//! order). Each frame goes through the node's path ([`Runner::step`] on the frame as
//! the sensor_msgs/Image a camera would publish), with the vehicle at the motion the
//! options give (default: at rest, heading 0). Pictures are separate scenes: the LSTM
//! starts afresh on each, and sees it `--warmup` times before the decision printed.
//! A bag's frames are one sequence: the warm-up is on its first frame only.

use anyhow::{Context, Result, bail};
use auv_bag::BagReader;
use auv_msgs::image::ImageView;
use auv_msgs::sensor_msgs::Image;
use auv_msgs::{cdr, image_file};
use auv_policy::{Mode, Model, Motion, Observation, Runner, Sampler, Step, Task};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

const USAGE: &str = "usage: policy_node decide --model M.onnx INPUT... [--warmup N] [--surge M_PER_S] [--heading DEG] [--json]
  INPUT: a picture (PNG, JPEG), a directory of pictures, or a bag (its camera/image_raw)";

struct Args {
    model: PathBuf,
    inputs: Vec<PathBuf>,
    warmup: usize,
    motion: Motion,
    json: bool,
}

fn parse(args: &[String]) -> Result<Args> {
    let mut model = None;
    let mut a = Args {
        model: PathBuf::new(),
        inputs: Vec::new(),
        warmup: 10,
        motion: Motion::default(),
        json: false,
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .with_context(|| format!("{flag} needs a value\n{USAGE}"))
        };
        let number = |flag: &str, v: String| -> Result<f64> {
            v.parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .with_context(|| format!("{flag} {v:?} is not a finite number"))
        };
        match arg.as_str() {
            "--model" => model = Some(PathBuf::from(value("--model")?)),
            "--warmup" => {
                let v = value("--warmup")?;
                a.warmup = v
                    .parse()
                    .with_context(|| format!("--warmup {v:?} is not a count of frames"))?;
            }
            "--surge" => a.motion.surge_m_s = number("--surge", value("--surge")?)?,
            "--heading" => {
                a.motion.heading_rad = number("--heading", value("--heading")?)?.to_radians()
            }
            "--json" => a.json = true,
            "-h" | "--help" => {
                println!(
                    "{USAGE}\n\n\
                     Prints per frame the action, the five thruster setpoints and the value.\n\
                     --warmup N   the LSTM sees each picture N times first (default 10)\n\
                     --surge V    the vehicle's surge velocity the frames are seen at (default 0), m/s\n\
                     --heading D  its heading (default 0), degrees"
                );
                std::process::exit(0);
            }
            flag if flag.starts_with("--") => bail!("unknown option {flag}\n{USAGE}"),
            input => a.inputs.push(PathBuf::from(input)),
        }
    }
    a.model = model.with_context(|| format!("--model is required\n{USAGE}"))?;
    if a.inputs.is_empty() {
        bail!("no pictures or bags given\n{USAGE}");
    }
    Ok(a)
}

/// A frame to decide on, and whether it continues the frame before (a bag's).
struct Frame {
    name: String,
    image: Image,
    continues: bool,
}

/// Whether `path` is a bag: an .mcap file, or a directory with one or metadata.yaml.
fn is_bag(path: &Path) -> bool {
    let mcap = |p: &Path| p.extension().is_some_and(|e| e == "mcap");
    match path.is_dir() {
        true => {
            path.join("metadata.yaml").exists()
                || std::fs::read_dir(path)
                    .map(|d| d.flatten().any(|e| mcap(&e.path())))
                    .unwrap_or(false)
        }
        false => mcap(path),
    }
}

/// The camera/image_raw frames of a bag, in order.
fn bag_frames(path: &Path, out: &mut Vec<Frame>) -> Result<()> {
    let reader = BagReader::open(path)?;
    let mut bad = None;
    let start = out.len();
    reader.read(|m| {
        if m.type_name() != "sensor_msgs/msg/Image" || !m.topic().ends_with("camera/image_raw") {
            return ControlFlow::Continue(());
        }
        match cdr::decode::<Image>(m.data) {
            Ok(image) => {
                let stamp = image.header.stamp;
                out.push(Frame {
                    name: format!("{}@{}.{:09}", path.display(), stamp.sec, stamp.nanosec),
                    image,
                    continues: out.len() > start,
                });
                ControlFlow::Continue(())
            }
            Err(e) => {
                bad = Some(format!("{}: {e}", m.location()));
                ControlFlow::Break(())
            }
        }
    })?;
    if let Some(why) = bad {
        bail!("{}: a camera frame does not decode: {why}", path.display());
    }
    if out.len() == start {
        bail!("{}: the bag has no camera/image_raw frames", path.display());
    }
    Ok(())
}

/// A picture: a scene of its own.
fn picture(path: &Path, frames: &mut Vec<Frame>) -> Result<()> {
    frames.push(Frame {
        name: path.display().to_string(),
        image: image_file::read(path)?,
        continues: false,
    });
    Ok(())
}

fn collect(inputs: &[PathBuf]) -> Result<Vec<Frame>> {
    let mut frames = Vec::new();
    for input in inputs {
        if is_bag(input) {
            bag_frames(input, &mut frames)?;
        } else if input.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(input)
                .with_context(|| format!("cannot list {}", input.display()))?
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: no pictures in the directory", input.display());
            }
            for f in &files {
                picture(f, &mut frames)?;
            }
        } else {
            picture(input, &mut frames)?;
        }
    }
    Ok(frames)
}

/// The decision on `frame`, after `warmup` unreported steps on it when it starts a
/// sequence.
fn decide(runner: &mut Runner, frame: &Frame, warmup: usize, motion: Motion) -> Result<Step> {
    let view = ImageView::of(&frame.image).with_context(|| frame.name.clone())?;
    let observation = || Observation::Pipeline {
        image: view,
        motion,
    };
    if !frame.continues {
        runner.reset(0);
        for _ in 0..warmup {
            runner
                .step(observation())
                .with_context(|| frame.name.clone())?;
        }
    }
    runner
        .step(observation())
        .with_context(|| frame.name.clone())
}

pub fn run(args: &[String]) -> Result<()> {
    let args = parse(args)?;
    let model = Model::load(&args.model).context("--model")?;
    if model.meta().task != Task::Pipeline {
        bail!(
            "{}: an {} model; decide runs camera (pipeline) models on pictures",
            args.model.display(),
            model.meta().task.name()
        );
    }
    let names = model.meta().action.names.clone();
    let mut runner = Runner::new(model, Sampler::new(Mode::Deterministic, 0));
    let frames = collect(&args.inputs)?;
    let mut rows = Vec::new();
    for frame in &frames {
        let step = decide(&mut runner, frame, args.warmup, args.motion)?;
        let d = &step.decision;
        rows.push(serde_json::json!({
            "frame": frame.name,
            "width": frame.image.width,
            "height": frame.image.height,
            "action": names.iter().zip(&d.action).map(|(n, a)| (n.clone(), serde_json::json!(a))).collect::<serde_json::Map<_, _>>(),
            "setpoints": d.setpoints,
            "value": d.value,
        }));
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    let actions: Vec<String> = names.iter().map(|n| format!("{n:>8}")).collect();
    println!(
        "{:<40} {} {:>34} {:>7}",
        "frame",
        actions.join(" "),
        "setpoints (5 thrusters)",
        "value"
    );
    for r in &rows {
        let action: Vec<String> = names
            .iter()
            .map(|n| format!("{:>8.3}", r["action"][n].as_f64().unwrap_or(f64::NAN)))
            .collect();
        let setpoints: Vec<String> = (0..5)
            .map(|i| format!("{:>6.3}", r["setpoints"][i].as_f64().unwrap_or(f64::NAN)))
            .collect();
        println!(
            "{:<40} {} {:>34} {:>7.3}",
            r["frame"].as_str().unwrap_or(""),
            action.join(" "),
            setpoints.join(" "),
            r["value"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
