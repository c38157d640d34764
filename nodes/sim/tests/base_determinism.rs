//! The same scenario and seed give the same drive, tick for tick; another seed another one;
//! and the drive honours the Ridgeback limits and the injected faults.

use std::path::PathBuf;

use bimscan_sim::base::scenario::Scenario;
use bimscan_sim::base::{drive_route, Tick};

fn fzk() -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../launch_configs/params/sim_base_fzk.yaml");
    Scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn drive(seed: u64) -> Vec<Tick> {
    let mut s = fzk();
    s.file.sim.seed = seed;
    let mut sim = s.simulator().unwrap();
    let route = s.route();
    drive_route(&mut sim, &route[..3], 60.0).unwrap()
}

#[test]
fn same_seed_same_drive_other_seed_other_noise() {
    let a = drive(7);
    let b = drive(7);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.t, y.t);
        assert_eq!(x.true_pose, y.true_pose);
        assert_eq!(x.odom_pose, y.odom_pose);
        assert_eq!(x.map_t_odom, y.map_t_odom);
        assert!(x
            .ranges
            .iter()
            .zip(&y.ranges)
            .all(|(p, q)| p == q || (p.is_nan() && q.is_nan())));
    }
    let c = drive(8);
    let differ = a
        .iter()
        .zip(&c)
        .filter(|(x, y)| x.ranges != y.ranges)
        .count();
    assert!(
        differ > a.len() / 2,
        "seed 8 repeats seed 7 in {differ} of {} scans",
        a.len()
    );
}

#[test]
fn limits_and_faults_are_honoured() {
    let ticks = drive(7);
    let s = fzk();
    let p = &s.file.sim;
    let mut faulty = 0;
    for w in ticks.windows(2) {
        let dt = w[1].t - w[0].t;
        assert!((dt - 1.0 / p.laser.rate_hz).abs() < 1e-9, "40 Hz scans");
        let speed =
            (w[1].true_pose.x - w[0].true_pose.x).hypot(w[1].true_pose.y - w[0].true_pose.y) / dt;
        assert!(
            speed <= p.max_speed + 1e-6,
            "speed {speed:.3} m/s at {:.2} s",
            w[1].t
        );
        assert_eq!(w[1].ranges.len(), 1081, "UST-10LX beams");
        faulty += usize::from(w[1].fault_active);
    }
    // The first two faults (4.0 and 9.0 s, 1.5 s each) fall inside the first three goals.
    assert!(faulty >= 2 * 60 - 2, "{faulty} ticks under a fault");
}
