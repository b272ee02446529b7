//! Fuzz entry points: one per class of outside data the nodes decode (CDR messages,
//! MCAP bags and their YAML, camera images, ONNX models, scenario and vehicle YAML,
//! ROS arguments and parameter files). Each takes arbitrary bytes and must return
//! without panicking, hanging or allocating without bound; where a decoder accepts
//! an input, the entry point also checks what the accepted value must satisfy.
//!
//! The same functions run under libFuzzer (`fuzz/libfuzzer`, driven by
//! `launch_scripts/fuzz.sh`), replay the committed corpora in `fuzz/corpus/<target>`
//! (`cargo test -p auv_fuzz`), and feed the seeded mutation tests
//! (tests/tests/malformed.rs). Each target's [`Target::seeds`] are valid inputs: the
//! start of its corpus.

pub mod bag;
pub mod cdr;
pub mod image;
pub mod model;
pub mod params;
pub mod world;

use std::path::PathBuf;

/// One fuzz target.
pub struct Target {
    /// The libFuzzer target's name and its corpus folder's.
    pub name: &'static str,
    /// Decodes `data`: true when it was accepted (and went the whole way through),
    /// false when refused; a panic is a bug.
    pub run: fn(&[u8]) -> bool,
    /// Valid inputs, each accepted by `run`.
    pub seeds: fn() -> Vec<Vec<u8>>,
}

/// Every target.
pub const TARGETS: &[Target] = &[
    Target {
        name: "cdr",
        run: cdr::run,
        seeds: cdr::seeds,
    },
    Target {
        name: "mcap",
        run: bag::run_mcap,
        seeds: bag::mcap_seeds,
    },
    Target {
        name: "bag_yaml",
        run: bag::run_yaml,
        seeds: bag::yaml_seeds,
    },
    Target {
        name: "image",
        run: image::run,
        seeds: image::seeds,
    },
    Target {
        name: "onnx",
        run: model::run,
        seeds: model::seeds,
    },
    Target {
        name: "scenario",
        run: world::run_scenario,
        seeds: world::scenario_seeds,
    },
    Target {
        name: "vehicle",
        run: world::run_vehicle,
        seeds: world::vehicle_seeds,
    },
    Target {
        name: "params",
        run: params::run,
        seeds: params::seeds,
    },
];

/// The target called `name`.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

/// The repository's root (for the shipped files the seeds are made from).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fuzz/ has a parent")
        .to_owned()
}

/// The committed corpus of target `name`.
pub fn corpus_dir(name: &str) -> PathBuf {
    repo_root().join("fuzz/corpus").join(name)
}

/// A file of this process and thread for decoders that read from a path, written
/// with `data`. The name is fixed per thread, so a fuzzing run reuses one file.
fn scratch_file(what: &str, extension: &str, data: &[u8]) -> PathBuf {
    let thread = format!("{:?}", std::thread::current().id());
    let thread: String = thread.chars().filter(char::is_ascii_digit).collect();
    let dir = std::env::temp_dir().join(format!("auv_fuzz_{}_{thread}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create the fuzz scratch folder");
    let path = dir.join(format!("{what}.{extension}"));
    std::fs::write(&path, data).expect("write the fuzz scratch file");
    path
}
