//! Known-answer scenes at σ = 2 mm: the acceptance figures, scored as the issue
//! defines matching, on a simulated multi-station scan with real occlusion.

// Shared with the `pipes_eval` benchmark, which uses all of it.
#[allow(dead_code)]
#[path = "../benches/common/eval.rs"]
mod eval;

use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_sim::scenes::pipes::{PipeScene, ScanSettings};
use eval::{evaluate, explain_pipe};

#[test]
fn plant_room_at_sigma_2mm_meets_the_acceptance_figures() {
    let (_, p) = load_pipeline("default", &[]).unwrap();
    let scene = PipeScene::plant_room();
    let settings = ScanSettings {
        stations: PipeScene::plant_room_stations(),
        angular_step: 0.0025,
        sigma: 0.002,
        seed: 11,
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let ev = evaluate(&scene, &settings, &p, dir.path(), false).unwrap();
    let s = &ev.score;
    eprintln!("{}", serde_json::to_string_pretty(s).unwrap());
    let explained: Vec<String> = s
        .false_positives
        .iter()
        .filter_map(|id| ev.output.network.pipes.iter().find(|p| p.id == *id))
        .map(|p| explain_pipe(p, &scene))
        .collect();
    assert!(
        s.visible_pipes >= 15,
        "scene must have enough visible pipes: {}",
        s.visible_pipes
    );
    assert!(
        s.recall >= 0.95,
        "straight recall {:.3} (missed {:?})",
        s.recall,
        s.missed
    );
    assert!(
        s.precision >= 0.95,
        "straight precision {:.3} (false positives {:#?})",
        s.precision,
        explained
    );
    assert!(s.visible_elbows >= 5, "{}", s.visible_elbows);
    assert!(s.elbow_recall >= 0.90, "elbow recall {:.3}", s.elbow_recall);
    assert!(
        s.median_radius_error_mm <= 2.0,
        "median radius error {:.2} mm",
        s.median_radius_error_mm
    );
    assert!(s.split_pipes.is_empty(), "split pipes {:?}", s.split_pipes);
}
