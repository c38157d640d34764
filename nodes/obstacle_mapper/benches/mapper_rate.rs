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

/// CPU time of this thread (s): what the mapper costs, without the time other processes
/// of a shared machine take the core away.
fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

use bimscan_obstacle_mapper::{MapperParams, ObstacleMapper, Outcome, ScanPipeline};

fn main() {
    let scn = common::fzk();
    let mut sim = common::simulator(&scn, true, true, None);
    let t0 = Instant::now();
    let ticks = common::drive(&mut sim, &scn);
    let sim_s = t0.elapsed().as_secs_f64();
    let robot = sim.robot().clone();
    let laser_frame = sim.laser().frame.clone();
    let mut best: Option<(Vec<f64>, Vec<f64>, f64)> = None;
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
        let mut per_scan_cpu = Vec::with_capacity(ticks.len());
        accepted = 0;
        // A scan waits for the next `map → odom` (20 Hz), so one call may gate none and the
        // next two: the time of a call is shared by the scans it gated, calls that gated
        // none carry over to the next.
        let (mut carried, mut carried_cpu) = (0.0, 0.0);
        let cpu0 = thread_cpu_s();
        for t in &ticks {
            let start = Instant::now();
            let c0 = thread_cpu_s();
            let out = common::feed(&mut pipe, t, &laser_frame);
            carried_cpu += thread_cpu_s() - c0;
            carried += start.elapsed().as_secs_f64();
            if !out.is_empty() {
                for _ in &out {
                    per_scan.push(carried / out.len() as f64);
                    per_scan_cpu.push(carried_cpu / out.len() as f64);
                }
                (carried, carried_cpu) = (0.0, 0.0);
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
        let cpu_total = thread_cpu_s() - cpu0;
        println!(
            "pass {pass}: mean {:.3} ms wall per scan, {:.3} ms CPU",
            mean * 1e3,
            1e3 * per_scan_cpu.iter().sum::<f64>() / per_scan_cpu.len() as f64
        );
        let better = best
            .as_ref()
            .is_none_or(|b| mean < b.0.iter().sum::<f64>() / b.0.len() as f64);
        if better {
            best = Some((per_scan, per_scan_cpu, cpu_total));
        }
    }
    let (mut per_scan, mut per_scan_cpu, cpu_total) = best.expect("three passes");
    per_scan.sort_by(f64::total_cmp);
    per_scan_cpu.sort_by(f64::total_cmp);
    let n = per_scan.len();
    let mean = per_scan.iter().sum::<f64>() / n as f64;
    let p99 = per_scan[((n as f64 * 0.99) as usize).min(n - 1)];
    let cpu_mean = per_scan_cpu.iter().sum::<f64>() / n as f64;
    let cpu_p99 = per_scan_cpu[((n as f64 * 0.99) as usize).min(n - 1)];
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
    println!(
        "mapper CPU per scan: mean {:.3} ms, p99 {:.3} ms, max {:.3} ms; {:.2} % of one core at 40 Hz (whole run: {:.2} s CPU for {:.1} s of scans)",
        cpu_mean * 1e3,
        cpu_p99 * 1e3,
        per_scan_cpu[n - 1] * 1e3,
        100.0 * 40.0 * cpu_mean,
        cpu_total,
        ticks.last().unwrap().t
    );
    println!("map_updated + blobs: {:.3} ms", map_s * 1e3);
}
