//! Every decoder of outside data (auv_fuzz's targets: CDR for each message type the
//! nodes read, the MCAP bag reader and its YAML, Image messages into the reward's
//! extractor and the policy's pipeline encoder, ONNX models through the contract
//! check, scenario and vehicle YAML, ROS arguments and parameter files), fed
//! thousands of seeded mutations of its seeds (bit flips, overwritten bytes, inflated
//! length fields, truncations, extensions): each input is accepted or refused, never
//! a panic. A panic names the target and the input (hex) so it can be replayed. The
//! coverage-guided version of the same targets is launch_scripts/fuzz.sh.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// One mutation of `valid`: a few random edits of one of several kinds.
fn mutate(valid: &[u8], rng: &mut Pcg64Mcg) -> Vec<u8> {
    let mut v = valid.to_vec();
    for _ in 0..rng.random_range(1..4) {
        let n = v.len().max(1);
        match rng.random_range(0..6) {
            0 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                v[i] ^= 1 << rng.random_range(0..8);
            }
            1 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                v[i] = rng.random();
            }
            // A 4- or 8-byte length field made huge (CDR sequences, MCAP records).
            2 if v.len() >= 8 => {
                let i = rng.random_range(0..v.len() - 7) & !3;
                let big: [u8; 4] = [0xff, 0xff, 0xff, rng.random_range(0..0x80)];
                v[i..i + 4].copy_from_slice(&big);
            }
            3 => v.truncate(rng.random_range(0..n)),
            4 => v.extend((0..rng.random_range(1..16)).map(|_| rng.random::<u8>())),
            _ if v.len() > 2 => {
                let i = rng.random_range(0..v.len() - 1);
                v.swap(i, i + 1);
            }
            _ => v.push(0),
        }
    }
    v
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

/// Feeds `count` mutations of each of target `name`'s seeds to it; fails naming the
/// input that made it panic. Some mutations must be refused and, for the targets
/// whose inputs have slack, some accepted: else the mutations tested nothing.
fn survives(name: &str, count: usize, seed: u64) {
    let target = auv_fuzz::target(name).expect("a fuzz target");
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let (mut accepted, mut refused) = (0, 0);
    for valid in (target.seeds)() {
        for _ in 0..count {
            let input = mutate(&valid, &mut rng);
            match catch_unwind(AssertUnwindSafe(|| (target.run)(&input))) {
                Ok(true) => accepted += 1,
                Ok(false) => refused += 1,
                Err(_) => panic!("{name} panicked on input {}", hex(&input)),
            }
        }
    }
    assert!(refused > 0, "{name}: no mutation was refused");
    assert!(accepted > 0, "{name}: no mutation was accepted");
}

#[test]
fn cdr_decoders_return_errors_on_malformed_payloads() {
    survives("cdr", 3000, 1);
}

#[test]
fn the_bag_reader_reports_damage_instead_of_panicking() {
    survives("mcap", 700, 2);
}

#[test]
fn bag_metadata_and_qos_yaml_are_parsed_or_refused() {
    survives("bag_yaml", 1500, 7);
}

#[test]
fn images_of_any_shape_and_encoding_are_refused_or_processed() {
    survives("image", 1000, 3);
}

#[test]
fn model_files_that_break_the_contract_are_refused() {
    survives("onnx", 400, 4);
}

#[test]
fn scenario_files_that_do_not_parse_or_validate_are_refused() {
    survives("scenario", 200, 5);
}

#[test]
fn vehicle_files_that_do_not_parse_or_validate_are_refused() {
    survives("vehicle", 800, 8);
}

#[test]
fn ros_arguments_and_parameter_files_are_parsed_or_refused() {
    survives("params", 3000, 6);
}
