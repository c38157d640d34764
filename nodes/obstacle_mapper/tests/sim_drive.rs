//! The acceptance run: the simulated Ridgeback drives the FZK-Haus ground floor
//! (`launch_configs/params/sim_base_fzk.yaml`) past hidden obstacles and a walking person,
//! with localization faults of ≥ 10 cm or ≥ 3° injected; the mapper, fed as the node is,
//! must reject the faulty scans, keep the good ones and find the obstacles (issue #8's
//! Done-when figures). `BIMSCAN_DEBUG_GATE=/tmp/gate.csv` writes the per-scan table.

mod common;

#[test]
fn gate_and_obstacles_on_a_simulated_drive() {
    let scn = common::fzk();
    let (sim, ticks) = common::drive_checked(&scn);
    let r = common::replay_and_evaluate(&scn, &sim, &ticks);
    common::assert_done_when("fzk seed 7", &r, 0.95);
}

#[test]
fn without_faults_every_scan_is_accepted_and_the_person_leaves_nothing() {
    // Same world, another seed, no faults: what the gate rejects here are false alarms.
    let scn = common::fzk();
    let mut sim = common::simulator(&scn, true, false, Some(11));
    let ticks = common::drive(&mut sim, &scn);
    let r = common::replay_and_evaluate(&scn, &sim, &ticks);
    println!("fzk seed 11 without faults: {r:?}");
    assert_eq!(r.gate.faulty, 0, "no fault injected, drift stays small");
    assert!(
        r.gate.accepted_rate() >= 0.95,
        "accepted {:.2} %",
        100.0 * r.gate.accepted_rate()
    );
    assert_eq!(r.on_walks, 0);
    assert!(
        r.score.precision() >= 0.95 && r.score.recall() >= 0.95,
        "{:?}",
        r.score
    );
}
