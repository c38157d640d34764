//! Record → offline tool → score: the FZK drive written to MCAP by sim_base's recorder and
//! run through `offline::run` (what `bimscan obstacles` does) gives the same verdicts as the
//! live replay, a `gate.csv` of the layout, and the Done-when figures.

mod common;

use bimscan_obstacle_mapper::{gate_csv, offline, MapperParams, Outcome};
use bimscan_sim::base::record::write_drive;

#[test]
fn recorded_drive_offline_matches_live_and_meets_the_figures() {
    let scn = common::fzk();
    let mut sim = common::simulator(&scn, true, true, None);
    let ticks = common::drive(&mut sim, &scn);
    let robot = sim.robot().clone();
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("drive.mcap");
    let summary = write_drive(&bag, &ticks, &robot, sim.params(), 0.0).unwrap();
    assert_eq!(summary.topic_counts["/scan"], ticks.len() as u64);
    assert_eq!(summary.topic_counts["/tf_static"], 1);

    let (live, live_outcomes) =
        common::replay(&ticks, &robot, MapperParams::default(), scn.map.clone());
    let run = offline::run(scn.map.clone(), &bag, "/scan", MapperParams::default()).unwrap();
    assert_eq!(run.outcomes.len(), ticks.len(), "one verdict per scan");
    assert!(run.bad_transforms.is_empty(), "{:?}", run.bad_transforms);
    let mut same = 0;
    for (a, b) in run.outcomes.iter().zip(&live_outcomes) {
        match (a, b) {
            (Outcome::Gated(a), Outcome::Gated(b)) => {
                assert!((a.stamp - b.stamp).abs() < 1e-6);
                same += usize::from(a.accepted == b.accepted && (a.ratio - b.ratio).abs() < 1e-3);
            }
            other => panic!("scan not placed: {other:?}"),
        }
    }
    // Ranges and poses go through CDR exactly; stamps through integer nanoseconds, which
    // can move an endpoint across a cell boundary, and the obstacle layer feeds back into
    // the ratio (returns on established obstacles leave it): a few verdicts may differ.
    assert!(
        same as f64 >= 0.995 * ticks.len() as f64,
        "{same} of {} verdicts agree",
        ticks.len()
    );
    let (live_map, _) = live.mapper.map_updated();
    let differing = live_map
        .data
        .iter()
        .zip(&run.map_updated.data)
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differing <= 2,
        "{differing} cells differ between live and offline"
    );
    assert_eq!(run.map_updated.geometry, scn.map.geometry);

    let csv = gate_csv(&run.outcomes);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("stamp,ratio,accepted"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), ticks.len());
    assert!(rows
        .iter()
        .all(|r| r.len() == 3 && (r[2] == "0" || r[2] == "1") && r[1].parse::<f64>().is_ok()));
    // Rows inside the first fault (4.0..5.5 s, 10 cm) are rejected.
    let during: Vec<_> = rows
        .iter()
        .filter(|r| (4.1..5.4).contains(&r[0].parse::<f64>().unwrap()))
        .collect();
    assert!(
        during.len() > 40 && during.iter().all(|r| r[2] == "0"),
        "{during:?}"
    );

    let r = common::evaluate(
        &ticks,
        &run.outcomes,
        &run.pipeline.mapper,
        sim.world(),
        &robot,
    );
    common::assert_done_when("fzk from MCAP", &r, 0.95);
}

#[test]
fn a_bag_without_scans_is_refused_by_name() {
    let scn = common::fzk();
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("empty.mcap");
    let mut w = bimscan_bag::BagWriter::create(&bag, Default::default()).unwrap();
    w.write_message("/tf", 0, 0, &bimscan_msgs::tf2_msgs::TFMessage::default())
        .unwrap();
    w.finish().unwrap();
    let e = offline::run(scn.map.clone(), &bag, "/scan", MapperParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("/scan"), "{e}");
    let e = offline::run(
        scn.map,
        &dir.path().join("missing.mcap"),
        "/scan",
        MapperParams::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("missing.mcap"), "{e}");
}
