//! bag_info: what `ros2 bag info` prints (files, size, duration, start/end, topics
//! with types and counts) plus chunk compression and any damage found; `--check`
//! decodes every message of a known type and lists those that fail; `--reindex`
//! rewrites metadata.yaml from the files (after a killed recorder).

use anyhow::Context;
use auv_bag::{BagReader, check_bag, reindex::reindex};
use clap::{Arg, ArgAction};
use std::path::PathBuf;

fn cli() -> clap::Command {
    clap::Command::new("bag_info")
        .about("Summarise a rosbag2 MCAP bag (directory or .mcap file)")
        .arg(Arg::new("bag").required(true).value_parser(clap::value_parser!(PathBuf)))
        .arg(
            Arg::new("check")
                .long("check")
                .action(ArgAction::SetTrue)
                .help("decode every message of a known type; exit 1 if any fails or the files are damaged"),
        )
        .arg(
            Arg::new("reindex")
                .long("reindex")
                .action(ArgAction::SetTrue)
                .help("rewrite metadata.yaml from what the files hold (recovers a killed recording)"),
        )
}

/// `Mon DD YYYY HH:MM:SS.nnnnnnnnn (sec.nsec)` in UTC, as `ros2 bag info` shows times.
fn format_time(ns: u64) -> String {
    let secs = ns / 1_000_000_000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let name = MONTHS[((month - 1) as usize).min(11)];
    format!(
        "{name} {day:>2} {year} {:02}:{:02}:{:02}.{:09} ({}.{:09})",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
        ns % 1_000_000_000,
        secs,
        ns % 1_000_000_000
    )
}

fn size_text(bytes: u64) -> String {
    let b = bytes as f64;
    match bytes {
        0..1024 => format!("{bytes} B"),
        1024..1_048_576 => format!("{:.1} KiB", b / 1024.0),
        1_048_576..1_073_741_824 => format!("{:.1} MiB", b / 1_048_576.0),
        _ => format!("{:.2} GiB", b / 1_073_741_824.0),
    }
}

fn main() -> anyhow::Result<()> {
    let args = cli().get_matches();
    let path = args
        .get_one::<PathBuf>("bag")
        .context("a bag path is required")?;
    if args.get_flag("reindex") {
        let m = reindex(path).with_context(|| format!("reindexing {}", path.display()))?;
        println!(
            "wrote {}: {} messages in {} files",
            path.join("metadata.yaml").display(),
            m.message_count,
            m.files.len()
        );
    }
    let reader = BagReader::open(path).with_context(|| format!("opening {}", path.display()))?;
    let checking = args.get_flag("check");
    let (report, check) = if checking {
        let check = check_bag(&reader)?;
        (check.read.clone(), Some(check))
    } else {
        (reader.summarize()?, None)
    };

    let names: Vec<String> = reader
        .files()
        .iter()
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    let size: u64 = reader
        .files()
        .iter()
        .filter_map(|f| std::fs::metadata(f).ok())
        .map(|m| m.len())
        .sum();
    let meta = reader.metadata();
    let compression: Vec<String> = report
        .chunk_compression
        .iter()
        .map(|(c, n)| format!("{} ({n} chunks)", if c.is_empty() { "none" } else { c }))
        .collect();
    println!("Files:             {}", names.join("\n                   "));
    println!("Bag size:          {}", size_text(size));
    println!("Storage id:        mcap");
    if let Some(m) = meta {
        println!("ROS Distro:        {}", m.ros_distro);
        println!("Metadata version:  {}", m.version);
    } else {
        println!(
            "Metadata:          none (no metadata.yaml: read from the files; --reindex writes one)"
        );
    }
    println!("Compression:       {}", compression.join(", "));
    let duration = report.duration_ns();
    println!(
        "Duration:          {}.{:09}s",
        duration / 1_000_000_000,
        duration % 1_000_000_000
    );
    if let (Some(start), Some(end)) = (report.start_ns, report.end_ns) {
        println!("Start:             {}", format_time(start));
        println!("End:               {}", format_time(end));
    }
    println!("Messages:          {}", report.messages);
    let width = report
        .topics
        .iter()
        .map(|t| t.name.len())
        .max()
        .unwrap_or(0);
    for (k, t) in report.topics.iter().enumerate() {
        let label = if k == 0 {
            "Topic information: "
        } else {
            "                   "
        };
        println!(
            "{label}Topic: {:width$} | Type: {} | Count: {} | Serialization Format: {}",
            t.name, t.type_name, t.count, t.message_encoding
        );
    }
    if let Some(m) = meta
        && m.message_count != report.messages
    {
        println!(
            "Note:              metadata.yaml counts {} messages, the files hold {}",
            m.message_count, report.messages
        );
    }
    for p in &report.problems {
        eprintln!("problem: {p}");
    }
    let Some(check) = check else {
        return Ok(());
    };
    println!(
        "Check:             {} decoded, {} bad, {} of unknown types{}",
        check.decoded,
        check.bad.len(),
        check.unknown_types.values().sum::<u64>(),
        if check.unknown_types.is_empty() {
            String::new()
        } else {
            format!(
                " ({})",
                check
                    .unknown_types
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    for topic in &check.schema_differs {
        println!("                   {topic}: schema text differs from auv_msgs' definition");
    }
    for bad in &check.bad {
        eprintln!("bad message: {bad}");
    }
    if !check.is_clean() {
        std::process::exit(1);
    }
    Ok(())
}
