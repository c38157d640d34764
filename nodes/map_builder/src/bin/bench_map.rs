//! Benchmark: `bimscan map` work (read + mesh + rasterize all storeys + bim.json) on a model.
//!
//! `cargo run --release -p bimscan-map-builder --bin bench_map -- MODEL.ifc [REPEATS]`
//! prints wall time per phase (best of REPEATS) and the peak resident memory (VmHWM).

use std::path::PathBuf;
use std::time::Instant;

use bimscan_bim::Model;
use bimscan_map_builder::{build_maps, MapParams, StoreySelection};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .ok_or_else(|| anyhow::anyhow!("usage: bench_map MODEL.ifc [REPEATS]"))?,
    );
    let repeats: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3);
    let params = MapParams::default();
    let (mut best_read, mut best_raster) = (f64::INFINITY, f64::INFINITY);
    let mut storeys = 0;
    let mut elements = 0;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let (model, _warnings) = Model::open(&path)?;
        let read = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let maps = build_maps(&model, &StoreySelection::All, &params)?;
        let raster = t1.elapsed().as_secs_f64();
        best_read = best_read.min(read);
        best_raster = best_raster.min(raster);
        storeys = maps.len();
        elements = model.elements().len();
    }
    println!(
        "{}: {} elements, {} storeys; best of {}: read+mesh {:.3} s, raster+bim.json {:.3} s, total {:.3} s; peak RSS {:.0} MB",
        path.display(),
        elements,
        storeys,
        repeats,
        best_read,
        best_raster,
        best_read + best_raster,
        bimscan_core::resources::peak_rss_mb()
    );
    Ok(())
}
