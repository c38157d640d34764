//! Can the mapper keep up with a UST-10LX at 40 Hz on under 10 % of one core?
//!
//! Simulates the acceptance drive (FZK-Haus ground floor, hidden obstacles, a person,
//! localization faults), then times the mapper alone on those scans as the node feeds it:
//! TF inserts, the lookup at each stamp, gate and integration, single-threaded. Prints the
//! mean, p99 and max time per scan, the share of one core 40 scans per second need, and the
//! time to build `/map_updated` with its blobs (done once per `publish_period_s`).
//!
//! `cargo bench -p bimscan-obstacle-mapper --bench mapper_rate` (release), or on the dev
//! build with the mapper and the grid crate optimized:
//! `cargo bench --profile dev -p bimscan-obstacle-mapper --bench mapper_rate --config
//! 'profile.dev.package.bimscan-obstacle-mapper.opt-level=3' --config
//! 'profile.dev.package.bimscan-maps.opt-level=3'`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use bimscan_obstacle_mapper::{MapperParams, ObstacleMapper, Outcome, ScanPipeline};

fn main() {
    let scn = common::fzk();
    let mut sim = common::simulator(&scn, true, true, None);
    let t0 = Instant::now();
    let ticks = common::drive(&mut sim, &scn);
    let sim_s = t0.elapsed().as_secs_f64();
    let robot = sim.robot().clone();
    let mut best: Option<Vec<f64>> = None;
    let mut accepted = 0usize;
    let mut map_s = f64::INFINITY;
    let mut blobs = 0;
    // Three passes; the fastest is reported (the machine is shared), all three printed.
    for pass in 0..3 {
        let mapper = ObstacleMapper::new(scn.map.clone(), MapperParams::default()).expect("mapper");
        let mut pipe = ScanPipeline::new(mapper, 10.0, 0.1, 0.2);
        for s in &robot.statics {
            pipe.add_transform(&s.parent, &s.child, 0.0, s.transform, true)
                .unwrap();
        }
        let mut per_scan = Vec::with_capacity(ticks.len());
        accepted = 0;
        // A scan waits for the next `map → odom` (20 Hz), so one call may gate none and the
        // next two: the time of a call is shared by the scans it gated, calls that gated
        // none carry over to the next.
        let mut carried = 0.0;
        for t in &ticks {
            let start = Instant::now();
            let out = common::feed(&mut pipe, t, &robot.laser_frame);
            carried += start.elapsed().as_secs_f64();
            if !out.is_empty() {
                for _ in &out {
                    per_scan.push(carried / out.len() as f64);
                }
                carried = 0.0;
            }
            accepted += out
                .iter()
                .filter(|o| matches!(o, Outcome::Gated(g) if g.accepted))
                .count();
        }
        let start = Instant::now();
        let (_, b) = pipe.mapper.map_updated();
        map_s = map_s.min(start.elapsed().as_secs_f64());
        blobs = b.len();
        let mean = per_scan.iter().sum::<f64>() / per_scan.len() as f64;
        println!("pass {pass}: mean {:.3} ms per scan", mean * 1e3);
        let better = best
            .as_ref()
            .is_none_or(|b| mean < b.iter().sum::<f64>() / b.len() as f64);
        if better {
            best = Some(per_scan);
        }
    }
    let mut per_scan = best.expect("three passes");
    per_scan.sort_by(f64::total_cmp);
    let n = per_scan.len();
    let mean = per_scan.iter().sum::<f64>() / n as f64;
    let p99 = per_scan[((n as f64 * 0.99) as usize).min(n - 1)];
    println!(
        "drive: {n} scans of {} beams ({:.1} s simulated in {sim_s:.2} s), {accepted} accepted, {blobs} blobs",
        ticks[0].ranges.len(),
        ticks.last().unwrap().t
    );
    println!(
        "mapper per scan: mean {:.3} ms, p99 {:.3} ms, max {:.3} ms (budget 2.5 ms)",
        mean * 1e3,
        p99 * 1e3,
        per_scan[n - 1] * 1e3
    );
    println!(
        "at 40 Hz: {:.2} % of one core (mean), {:.2} % at p99",
        100.0 * 40.0 * mean,
        100.0 * 40.0 * p99
    );
    println!("map_updated + blobs: {:.3} ms", map_s * 1e3);
}
