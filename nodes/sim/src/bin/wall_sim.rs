//! Writes a known-answer room to files: `wall_sim ROOM POINTS OUT_DIR` (ROOM = rect, lshape
//! or diagonal) writes `OUT_DIR/cloud.ply` (the simulated multi-station scan, map frame),
//! `OUT_DIR/design.ifc` (the design model) and `OUT_DIR/truth.json` (GlobalId of each wall,
//! whether the scan sees it, the true offsets, lengths and clear height). For the node's
//! interop check, the benchmark peers and trying `bimscan walls` by hand.

use std::path::PathBuf;

use anyhow::{bail, Context};
use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_sim::scenes::walls::scan::{scan, step_for_count};
use bimscan_sim::scenes::walls::{self, ifc::design_ifc, truth, ScanSpec};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [room, points, out] = args.as_slice() else {
        bail!("usage: wall_sim rect|lshape|diagonal POINTS OUT_DIR");
    };
    let points: usize = points
        .parse()
        .ok()
        .filter(|&n| n >= 10_000)
        .with_context(|| format!("POINTS '{points}' must be an integer >= 10000"))?;
    let (spec, stations) = walls::named_room(room)
        .with_context(|| format!("unknown room '{room}' (rect, lshape, diagonal)"))?;
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let design = design_ifc(&spec).context("writing the design IFC")?;
    let step = step_for_count(&spec, &stations, points);
    let s = scan(&spec, &ScanSpec::new(stations, step));
    let ply = out.join("cloud.ply");
    write_ply(&ply, &s.cloud, &PlyWriteOptions::default())
        .with_context(|| format!("writing {}", ply.display()))?;
    std::fs::write(out.join("design.ifc"), &design.text).context("writing design.ifc")?;
    let n = spec.wall_count();
    let seen: Vec<usize> = (0..n)
        .map(|i| s.labels.iter().filter(|&&l| l == i as u32).count())
        .collect();
    let t = serde_json::json!({
        "room": spec.name,
        "points": s.cloud.len(),
        "wall_ids": design.wall_ids,
        "wall_points": seen,
        "offset_mm": (0..n).map(|i| truth::wall_offset(&spec, i) * 1e3).collect::<Vec<_>>(),
        "length_m": (0..n).map(|i| truth::wall_length(&spec, i)).collect::<Vec<_>>(),
        "clear_height_m": truth::clear_height(&spec),
    });
    std::fs::write(out.join("truth.json"), serde_json::to_string_pretty(&t)?)
        .context("writing truth.json")?;
    println!(
        "{}: {} points, {} walls -> {}",
        spec.name,
        s.cloud.len(),
        n,
        out.display()
    );
    Ok(())
}
