//! Can the mapper keep up with a UST-10LX at 40 Hz on under 10 % of one core?
//!
//! Simulates the acceptance drive (FZK-Haus ground floor, hidden obstacles, a person,
//! localization faults), then times the mapper alone on those scans: TF lookup at each
//! stamp, gate, integration, single-threaded. Prints the mean and p99 time per scan and the
//! share of one core that 40 scans per second need; also the time to build `/map_updated`.
//!
//! `cargo bench -p bimscan-obstacle-mapper --bench mapper_rate`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use bimscan_obstacle_mapper::{MapperParams, ObstacleMapper, ScanPipeline};

fn main() {
    let mut sim = common::simulator(true, common::faults(), 7);
    let t0 = Instant::now();
    let ticks = common::drive(&mut sim);
    let sim_s = t0.elapsed().as_secs_f64();
    let robot = sim.robot().clone();
    let mapper = ObstacleMapper::new(common::fzk_map(), MapperParams::default()).expect("mapper");
    let mut pipe = ScanPipeline::new(mapper, 10.0, 0.1, 0.2);
    for s in &robot.statics {
        pipe.add_transform(&s.parent, &s.child, 0.0, s.transform, true)
            .unwrap();
    }
    let mut per_scan = Vec::with_capacity(ticks.len());
    let mut accepted = 0usize;
    for t in &ticks {
        let start = Instant::now();
        let out = common::feed(&mut pipe, t, &robot.laser_frame);
        per_scan.push(start.elapsed().as_secs_f64());
        accepted += out
            .iter()
            .filter(|o| matches!(o, bimscan_obstacle_mapper::Outcome::Gated(g) if g.accepted))
            .count();
    }
    let start = Instant::now();
    let (_, blobs) = pipe.mapper.map_updated();
    let map_s = start.elapsed().as_secs_f64();
    per_scan.sort_by(f64::total_cmp);
    let n = per_scan.len();
    let mean = per_scan.iter().sum::<f64>() / n as f64;
    let p99 = per_scan[(n as f64 * 0.99) as usize - 1];
    println!("drive: {n} scans of {} beams ({:.1} s simulated in {sim_s:.2} s), {accepted} accepted, {} blobs", ticks[0].ranges.len(), ticks.last().unwrap().t, blobs.len());
    println!(
        "mapper per scan: mean {:.3} ms, p99 {:.3} ms, max {:.3} ms",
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
