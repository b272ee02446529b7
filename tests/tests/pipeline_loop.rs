//! The pipeline closed loop over DDS with the shipped CNN-LSTM: girona_sim (lockstep),
//! camera_publisher and policy_node as separate processes in the private network
//! namespace, one held-out episode of a generated 220 m pipe with bends: followed
//! past its end, never more than 1.5 m off its centre line, on the same track as the
//! trainer's in-process evaluation of the same seed.

use auv_sim::world::{World, episode_seed};
use auv_tests::harness::repo_root;
use auv_tests::tracks::{assert_on_track, lockstep_episode};
use auv_train::pipeline_eval::{evaluate_pipeline, pipeline_track};
use std::time::Duration;

/// How far the graph's track may stray from the in-process one of the same seed, m:
/// both run the same code on the same inputs in lockstep (the obstacle loop's tracks
/// are identical to the last bit); the tolerance only allows for a different
/// floating-point summation order should one appear.
const TRACK_TOLERANCE_M: f64 = 1e-9;

/// How far off the pipe's centre line the graph's track may be, m (the camera sees
/// about 2 m to each side at the look-ahead point).
const MAX_OFFSET_M: f64 = 1.5;

#[test]
fn the_shipped_pipeline_policy_follows_a_generated_pipe_over_dds() {
    let root = repo_root();
    let scenario = root.join("scenarios/pipeline_generated.yaml");
    let model = root.join("nodes/policy/models/pipeline.onnx");
    // A seed training never used (training seeds stay below 2^40): the second of
    // the held-out evaluation's (the first starts off the pipe and finds it again).
    let seed = 1099511627777;
    let run = lockstep_episode(
        &scenario,
        seed,
        &["camera_publisher"],
        &model,
        Duration::from_secs(400),
    );
    let log = &run.log;
    assert_eq!(run.count("Done"), 1, "past the pipe's end: {log}");
    assert_eq!(run.count("Timeout") + run.count("Collision"), 0, "{log}");
    // Position by position against the trainer's in-process evaluation of the same
    // seed (the same simulator, camera, extraction, encoder and ONNX file), which
    // also follows the pipe to its end.
    let graph = &run.track;
    let scenario = auv_sim::Scenario::load(&scenario).unwrap();
    // Along the pipe of this episode, as girona_sim built it.
    let layout = World::for_episode(&scenario.spec.world, episode_seed(seed, 0)).unwrap();
    let World::Pipeline(field) = layout.world else {
        panic!("a pipeline world");
    };
    let relations: Vec<_> = graph.values().map(|&(x, y)| field.relate([x, y])).collect();
    let worst_offset = relations.iter().map(|r| r.distance_m).fold(0.0, f64::max);
    let along = relations.iter().map(|r| r.along_m).fold(0.0, f64::max);
    eprintln!("graph: {along:.1} m along the pipe, at most {worst_offset:.2} m off it");
    assert!(
        worst_offset <= MAX_OFFSET_M,
        "{worst_offset} m off the pipe"
    );
    assert!(
        along >= 200.0,
        "followed {along} m of {} m",
        field.length_m()
    );
    let report = evaluate_pipeline(&model, &scenario, &Default::default(), 1, seed).unwrap();
    let episode = &report.per_episode[0];
    assert!(episode.ending == "done" && !episode.lost, "{report:#?}");
    let track = pipeline_track(&model, &scenario, &Default::default(), seed).unwrap();
    assert_on_track(graph, &track, TRACK_TOLERANCE_M);
}
