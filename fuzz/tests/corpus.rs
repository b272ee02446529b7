//! Regression: every committed corpus input (fuzz/corpus/<target>/, the seeds plus
//! what fuzzing found, crashes that were fixed included) through its target, and each
//! target's seeds through it too. A panic names the target and the file.

use auv_fuzz::{TARGETS, corpus_dir};
use std::panic::{AssertUnwindSafe, catch_unwind};

#[test]
fn every_corpus_input_decodes_or_is_refused_without_a_panic() {
    let mut failures = Vec::new();
    for target in TARGETS {
        let dir = corpus_dir(target.name);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: no corpus: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        assert!(
            files.len() >= (target.seeds)().len(),
            "{}: {} inputs, fewer than the target's seeds (run launch_scripts/fuzz.sh --seed)",
            dir.display(),
            files.len()
        );
        for file in files {
            let data = std::fs::read(&file).unwrap();
            if catch_unwind(AssertUnwindSafe(|| (target.run)(&data))).is_err() {
                failures.push(format!("{} on {}", target.name, file.display()));
            }
        }
    }
    assert!(failures.is_empty(), "panicked: {failures:#?}");
}

/// A refused seed would start the fuzzer outside the decoder's accepting paths.
#[test]
fn every_seed_is_accepted_by_its_target() {
    for target in TARGETS {
        for (k, seed) in (target.seeds)().iter().enumerate() {
            assert!((target.run)(seed), "{} refuses its seed {k}", target.name);
        }
    }
}
