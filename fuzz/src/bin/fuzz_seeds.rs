//! Writes each fuzz target's seeds into its corpus folder (`seed-<k>`), so a corpus
//! starts from valid inputs: `fuzz_seeds [CORPUS_ROOT] [TARGET...]`, by default
//! fuzz/corpus and every target. Other files there are kept.

use anyhow::{Context, bail};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1).peekable();
    let root = match args.peek() {
        Some(a) if auv_fuzz::target(a).is_none() => PathBuf::from(args.next().unwrap_or_default()),
        _ => auv_fuzz::repo_root().join("fuzz/corpus"),
    };
    let names: Vec<String> = args.collect();
    for name in &names {
        if auv_fuzz::target(name).is_none() {
            let known: Vec<_> = auv_fuzz::TARGETS.iter().map(|t| t.name).collect();
            bail!("unknown target {name} (targets: {})", known.join(", "));
        }
    }
    for target in auv_fuzz::TARGETS {
        if !names.is_empty() && !names.iter().any(|n| n == target.name) {
            continue;
        }
        let dir = root.join(target.name);
        std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
        let seeds = (target.seeds)();
        for (k, seed) in seeds.iter().enumerate() {
            let path = dir.join(format!("seed-{k}"));
            std::fs::write(&path, seed).with_context(|| format!("write {}", path.display()))?;
        }
        println!(
            "{}: {} seeds in {}",
            target.name,
            seeds.len(),
            dir.display()
        );
    }
    Ok(())
}
