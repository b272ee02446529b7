//! `girona_sim --headless`: run the library for a duration with fixed setpoints and
//! print the final state (JSON or text), optionally the trajectory as CSV.

use anyhow::{Context, Result, bail};
use auv_sim::{Command, Scenario, Simulator, frames};
use clap::{Arg, ArgAction, value_parser};
use std::io::Write;
use std::path::PathBuf;

fn cli() -> clap::Command {
    clap::Command::new("girona_sim --headless")
        .about(
            "Runs the Girona 500 dynamics without ROS: fixed thruster setpoints for a \
             duration, then prints the final pose (world ENU) and body velocities (FLU).",
        )
        .arg(
            Arg::new("headless")
                .long("headless")
                .action(ArgAction::SetTrue)
                .required(true),
        )
        .arg(
            Arg::new("duration")
                .long("duration")
                .value_name("S")
                .help("sim time to run, seconds")
                .allow_negative_numbers(true)
                .value_parser(value_parser!(f64))
                .required(true),
        )
        .arg(
            Arg::new("setpoints")
                .long("setpoints")
                .value_name("A,B,C,D,E")
                .help("one setpoint per thruster in [-1, 1], in the vehicle file's order")
                .value_delimiter(',')
                .allow_negative_numbers(true)
                .value_parser(value_parser!(f64))
                .required(true),
        )
        .arg(
            Arg::new("world")
                .long("world")
                .value_name("FILE")
                .help("scenario file [default: scenarios/open_water.yaml]")
                .value_parser(value_parser!(PathBuf)),
        )
        .arg(
            Arg::new("seed")
                .long("seed")
                .value_parser(value_parser!(u64))
                .default_value("0"),
        )
        .arg(
            Arg::new("json")
                .long("json")
                .help("print the final state as one JSON object")
                .action(ArgAction::SetTrue),
        )
        .arg(
            Arg::new("csv")
                .long("csv")
                .value_name("FILE")
                .help("write the trajectory, one row per control step")
                .value_parser(value_parser!(PathBuf)),
        )
}

const CSV_HEADER: &str =
    "t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,u_m_s,v_m_s,w_m_s,p_rad_s,q_rad_s,r_rad_s";

fn csv_row(sim: &Simulator) -> String {
    let p = sim.position_enu();
    let (roll, pitch, yaw) = sim.attitude_enu().euler_angles();
    let t = sim.twist_flu();
    let mut fields = vec![sim.time_ns() as f64 * 1e-9, p.x, p.y, p.z, roll, pitch, yaw];
    fields.extend(t.iter());
    let text: Vec<String> = fields.iter().map(|v| format!("{v}")).collect();
    text.join(",")
}

pub fn run(args: &[String]) -> Result<()> {
    let args: Vec<&String> = args.iter().take_while(|a| *a != "--ros-args").collect();
    let m = cli()
        .try_get_matches_from(args)
        .unwrap_or_else(|e| e.exit());
    let duration = *m.get_one::<f64>("duration").context("--duration")?;
    if !(duration.is_finite() && duration >= 0.0) {
        bail!("--duration must be a non-negative number of seconds, got {duration}");
    }
    let setpoints: Vec<f64> = m
        .get_many::<f64>("setpoints")
        .context("--setpoints")?
        .copied()
        .collect();
    let world = m
        .get_one::<PathBuf>("world")
        .cloned()
        .unwrap_or_else(|| PathBuf::from(super::default_scenario("open_water.yaml")));
    let seed = *m.get_one::<u64>("seed").context("--seed")?;
    let scenario = Scenario::load(&world)?;
    let (mut sim, _) = Simulator::new(scenario, seed)?;
    sim.validate(Command::Setpoints(&setpoints))
        .with_context(|| format!("--setpoints {setpoints:?}"))?;

    let mut csv = match m.get_one::<PathBuf>("csv") {
        Some(path) => {
            let file = std::fs::File::create(path)
                .with_context(|| format!("cannot create {}", path.display()))?;
            let mut w = std::io::BufWriter::new(file);
            writeln!(w, "{CSV_HEADER}")?;
            writeln!(w, "{}", csv_row(&sim))?;
            Some(w)
        }
        None => None,
    };
    let period_s = sim.scenario().control_period_ns as f64 * 1e-9;
    let steps = (duration / period_s).round() as u64;
    let mut events = Vec::new();
    for _ in 0..steps {
        events.extend(sim.step(Command::Setpoints(&setpoints))?);
        if let Some(w) = &mut csv {
            writeln!(w, "{}", csv_row(&sim))?;
        }
    }
    if let Some(mut w) = csv {
        w.flush()?;
    }
    let p = sim.position_enu();
    let q = sim.attitude_enu();
    let (roll, pitch, yaw) = q.euler_angles();
    let t = sim.twist_flu();
    if m.get_flag("json") {
        let events: Vec<_> = events
            .iter()
            .map(|e| {
                serde_json::json!({
                    "kind": format!("{:?}", e.kind),
                    "time_s": e.time_ns as f64 * 1e-9,
                    "waypoint_index": e.waypoint_index,
                })
            })
            .collect();
        let out = serde_json::json!({
            "scenario": sim.scenario().describe(),
            "vehicle": sim.scenario().vehicle.name,
            "time_s": sim.time_ns() as f64 * 1e-9,
            "frame": "world ENU, body FLU (REP-103)",
            "position_m": [p.x, p.y, p.z],
            "orientation_xyzw": [q.i, q.j, q.k, q.w],
            "rpy_rad": [roll, pitch, yaw],
            "body_velocity": {
                "u_m_s": t[0], "v_m_s": t[1], "w_m_s": t[2],
                "p_rad_s": t[3], "q_rad_s": t[4], "r_rad_s": t[5],
            },
            "events": events,
        });
        println!("{out}");
    } else {
        println!(
            "t = {:.2} s  position ENU ({:.3}, {:.3}, {:.3}) m  rpy ({:.4}, {:.4}, {:.4}) rad (yaw {:.1} deg)",
            sim.time_ns() as f64 * 1e-9,
            p.x,
            p.y,
            p.z,
            roll,
            pitch,
            yaw,
            frames::wrap_angle(yaw).to_degrees()
        );
        println!(
            "body FLU  u {:.4} v {:.4} w {:.4} m/s  p {:.4} q {:.4} r {:.4} rad/s",
            t[0], t[1], t[2], t[3], t[4], t[5]
        );
        for e in &events {
            println!("event {:?} at {:.1} s", e.kind, e.time_ns as f64 * 1e-9);
        }
    }
    Ok(())
}
