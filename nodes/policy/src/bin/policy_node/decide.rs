//! `policy_node decide --model M.onnx INPUT... [--warmup N] [--json]`: a camera
//! model's decisions on a user's own frames, before a dive. INPUT is a picture (PNG,
//! JPEG), a directory of them (in name order), or a bag (its camera/image_raw, in
//! order). Each frame goes through the node's path ([`Runner::step`] on the frame as
//! the sensor_msgs/Image a camera would publish), with the vehicle at the motion the
//! options give (default: at rest, heading 0). Pictures are separate scenes: the LSTM
//! starts afresh on each, and sees it `--warmup` times before the decision printed.
//! A bag's frames are one sequence per episode (an episode/events RESET starts the
//! next): the warm-up is on each sequence's first frame only. Frames are read and
//! decided one at a time, so a long bag needs no more memory than a short one. For a
//! model with the centre-line input, each row also gives the centre line it was
//! given (the extraction of the frame, as the node runs it).

use anyhow::{Context, Result, bail};
use auv_bag::BagReader;
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::image::ImageView;
use auv_msgs::sensor_msgs::Image;
use auv_msgs::{cdr, image_file};
use auv_policy::{Mode, Model, Motion, Observation, Runner, Sampler, Step, Task};
use auv_reward::CentreLine;
use clap::{Arg, ArgAction, value_parser};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

fn cli() -> clap::Command {
    clap::Command::new("decide")
        .bin_name("policy_node decide")
        .about("A camera model's decisions on pictures, directories of them, or a bag's camera/image_raw: per frame the action, the five thruster setpoints and the value")
        .arg(Arg::new("model").long("model").required(true).value_parser(value_parser!(PathBuf)).help("the pipeline model (ONNX, docs/policy_contract.md)"))
        .arg(Arg::new("input").required(true).num_args(1..).value_parser(value_parser!(PathBuf)).help("a picture (PNG, JPEG), a directory of pictures, or a bag"))
        .arg(Arg::new("warmup").long("warmup").default_value("10").value_parser(value_parser!(usize)).help("the LSTM sees each picture this many times first"))
        .arg(Arg::new("surge").long("surge").default_value("0").value_parser(finite).help("the surge velocity the frames are seen at, m/s"))
        .arg(Arg::new("heading").long("heading").default_value("0").value_parser(finite).help("the heading the frames are seen at, degrees"))
        .arg(Arg::new("json").long("json").action(ArgAction::SetTrue).help("print JSON"))
}

/// A finite number.
fn finite(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{text:?} is not a finite number"))
}

struct Args {
    model: PathBuf,
    inputs: Vec<PathBuf>,
    warmup: usize,
    motion: Motion,
    json: bool,
}

fn parse(args: &[String]) -> Result<Args> {
    let m = cli()
        .try_get_matches_from(std::iter::once("decide".to_owned()).chain(args.iter().cloned()))
        .unwrap_or_else(|e| e.exit());
    Ok(Args {
        model: m.get_one::<PathBuf>("model").cloned().unwrap_or_default(),
        inputs: m
            .get_many::<PathBuf>("input")
            .into_iter()
            .flatten()
            .cloned()
            .collect(),
        warmup: *m.get_one::<usize>("warmup").unwrap_or(&10),
        motion: Motion {
            surge_m_s: *m.get_one::<f64>("surge").unwrap_or(&0.0),
            heading_rad: m.get_one::<f64>("heading").unwrap_or(&0.0).to_radians(),
            ..Motion::default()
        },
        json: m.get_flag("json"),
    })
}

/// A frame to decide on, and whether it continues the frame before (a bag's, in the
/// same episode).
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

/// Each camera/image_raw frame of a bag, in order, to `visit`, one at a time (a dive's
/// bag does not fit in memory as frames); an episode/events RESET starts a new
/// sequence.
fn bag_frames(path: &Path, visit: &mut impl FnMut(Frame) -> Result<()>) -> Result<()> {
    let reader = BagReader::open(path)?;
    let mut failed = None;
    let (mut frames, mut continues) = (0, false);
    reader.read(|m| {
        let mut handle = || -> Result<()> {
            match m.type_name() {
                "auv_msgs/msg/EpisodeEvent" => {
                    let e = cdr::decode::<EpisodeEvent>(m.data)
                        .map_err(|e| anyhow::anyhow!("{}: {e}", m.location()))?;
                    continues &= e.kind != EpisodeEvent::RESET;
                    Ok(())
                }
                "sensor_msgs/msg/Image" if m.topic().ends_with("camera/image_raw") => {
                    let image = cdr::decode::<Image>(m.data).map_err(|e| {
                        anyhow::anyhow!("{}: a camera frame does not decode: {e}", m.location())
                    })?;
                    let stamp = image.header.stamp;
                    frames += 1;
                    let frame = Frame {
                        name: format!("{}@{}.{:09}", path.display(), stamp.sec, stamp.nanosec),
                        image,
                        continues,
                    };
                    continues = true;
                    visit(frame)
                }
                _ => Ok(()),
            }
        };
        match handle() {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                failed = Some(e);
                ControlFlow::Break(())
            }
        }
    })?;
    if let Some(e) = failed {
        return Err(e.context(path.display().to_string()));
    }
    if frames == 0 {
        bail!("{}: the bag has no camera/image_raw frames", path.display());
    }
    Ok(())
}

/// A picture: a scene of its own.
fn picture(path: &Path) -> Result<Frame> {
    Ok(Frame {
        name: path.display().to_string(),
        image: image_file::read(path)?,
        continues: false,
    })
}

/// Every frame of `inputs`, in order, to `visit`.
fn for_each_frame(inputs: &[PathBuf], mut visit: impl FnMut(Frame) -> Result<()>) -> Result<()> {
    for input in inputs {
        if is_bag(input) {
            bag_frames(input, &mut visit)?;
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
                visit(picture(f)?)?;
            }
        } else {
            visit(picture(input)?)?;
        }
    }
    Ok(())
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
    let mut rows = Vec::new();
    for_each_frame(&args.inputs, |frame| {
        let step = decide(&mut runner, &frame, args.warmup, args.motion)?;
        let d = &step.decision;
        let mut row = serde_json::json!({
            "frame": frame.name,
            "width": frame.image.width,
            "height": frame.image.height,
            "action": names.iter().zip(&d.action).map(|(n, a)| (n.clone(), serde_json::json!(a))).collect::<serde_json::Map<_, _>>(),
            "setpoints": d.setpoints,
            "value": d.value,
        });
        if let Some(c) = runner.centre_line() {
            row["centre_line"] = centre_line_json(c);
        }
        rows.push(row);
        Ok(())
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    let actions: Vec<String> = names.iter().map(|n| format!("{n:>8}")).collect();
    let with_line = rows.iter().any(|r| r.get("centre_line").is_some());
    println!(
        "{:<40} {} {:>34} {:>7}{}",
        "frame",
        actions.join(" "),
        "setpoints (5 thrusters)",
        "value",
        if with_line {
            "  centre line it was given"
        } else {
            ""
        }
    );
    for r in &rows {
        let action: Vec<String> = names
            .iter()
            .map(|n| format!("{:>8.3}", r["action"][n].as_f64().unwrap_or(f64::NAN)))
            .collect();
        let setpoints: Vec<String> = (0..5)
            .map(|i| format!("{:>6.3}", r["setpoints"][i].as_f64().unwrap_or(f64::NAN)))
            .collect();
        let line = match r.get("centre_line") {
            Some(c) if c["detected"] == true => format!(
                "  {:+.1} deg, {:+.0} px from the centre",
                c["angle_deg"].as_f64().unwrap_or(f64::NAN),
                c["offset_px"].as_f64().unwrap_or(f64::NAN)
            ),
            Some(_) => "  no pipe found".to_owned(),
            None => String::new(),
        };
        println!(
            "{:<40} {} {:>34} {:>7.3}{line}",
            r["frame"].as_str().unwrap_or(""),
            action.join(" "),
            setpoints.join(" "),
            r["value"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}

/// The centre line a model with that input was given: its angle from the image's
/// vertical (positive leaning right towards the top), deg, and its signed distance
/// from the image centre along its normal, px.
fn centre_line_json(c: &CentreLine) -> serde_json::Value {
    if !c.detected {
        return serde_json::json!({"detected": false});
    }
    serde_json::json!({
        "detected": true,
        "angle_deg": c.heading.to_degrees(),
        "offset_px": c.offset,
    })
}
