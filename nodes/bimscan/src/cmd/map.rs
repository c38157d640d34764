//! `bimscan map`: IFC model -> per-storey Nav2 map + PNG + bim.json.
//!
//! Layout (always, also for a single storey): `DIR/<NN>_<storey slug>/{map.yaml, map.pgm,
//! map.png, bim.json}` with `NN` the storey index in elevation order, plus
//! `DIR/summary.json` (storeys written, warnings, timings).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use bimscan_map_builder::{open_and_build, write_storey, DoorMode, MapParams, StoreySelection};

/// Arguments of `bimscan map`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The IFC model (STEP, IFC2X3/IFC4/IFC4X3).
    pub model: PathBuf,
    /// Storey by name or index (elevation order), or `all`.
    #[arg(long, default_value = "all")]
    pub storey: String,
    /// Cell size in metres.
    #[arg(long, default_value_t = 0.05)]
    pub resolution: f64,
    /// Band above the storey elevation, metres: LOW HIGH.
    #[arg(long, num_args = 2, value_names = ["LOW", "HIGH"], default_values_t = [0.2, 1.8], allow_negative_numbers = true)]
    pub band: Vec<f64>,
    /// Doors open (passable) or closed (blocking).
    #[arg(long, default_value = "open", value_parser = ["open", "closed"])]
    pub doors: String,
    /// Output directory.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Runs `bimscan map`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let params = MapParams {
        resolution: args.resolution,
        band: [args.band[0], args.band[1]],
        doors: args.doors.parse::<DoorMode>()?,
        ..MapParams::default()
    };
    params.validate()?;
    let selection = if args.storey == "all" {
        StoreySelection::All
    } else {
        StoreySelection::One(args.storey.clone())
    };
    let (model, maps, warnings, summary) = open_and_build(&args.model, &selection, &params)
        .with_context(|| format!("mapping {}", args.model.display()))?;
    for m in &maps {
        let dir = args.output.join(&m.dir_name);
        write_storey(m, &model, &dir)?;
    }
    let total_s = t0.elapsed().as_secs_f64();

    let mut by_kind: std::collections::BTreeMap<String, usize> = Default::default();
    for w in &warnings {
        *by_kind.entry(format!("{:?}", w.kind)).or_default() += 1;
    }
    println!(
        "{}: {} ({}), {} entities, {} elements read, {} with geometry",
        model.info().file_name,
        model.info().schema,
        if model.info().length_unit_to_m == 1.0 {
            "m".to_string()
        } else {
            format!("unit {} m", model.info().length_unit_to_m)
        },
        model.info().entity_count,
        summary.elements,
        summary.meshed
    );
    let skipped = summary.elements - summary.meshed;
    println!(
        "skipped (no geometry): {skipped}; warnings: {} {:?}",
        warnings.len(),
        by_kind
    );
    for w in warnings.iter().take(20) {
        println!("  warning: {w}");
    }
    if warnings.len() > 20 {
        println!("  ... {} more in summary.json", warnings.len() - 20);
    }
    for m in &maps {
        let occ = m.raster.occupied.iter().filter(|o| **o).count();
        println!(
            "  {}/map.yaml  {}x{} cells, {} occupied, {} walls, {} doors, {} spaces{}",
            m.dir_name,
            m.raster.grid.geometry.width,
            m.raster.grid.geometry.height,
            occ,
            m.bim.walls.len(),
            m.bim.doors.len(),
            m.bim.spaces.len(),
            if m.raster.enclosure_leak {
                ", envelope open (no unknown)"
            } else {
                ""
            }
        );
    }
    println!(
        "time: read {:.3} s, raster {:.3} s, total {:.3} s",
        summary.read_s, summary.raster_s, total_s
    );

    let json = serde_json::json!({
        "model": model.info(),
        "parameters": params,
        "storeys": maps.iter().map(|m| serde_json::json!({
            "dir": m.dir_name, "name": m.bim.storey.name, "elevation": m.bim.storey.elevation,
            "enclosure_leak": m.raster.enclosure_leak,
        })).collect::<Vec<_>>(),
        "elements": summary.elements, "meshed": summary.meshed,
        "warnings": warnings,
        "timings_s": {"read": summary.read_s, "raster": summary.raster_s, "total": total_s},
    });
    std::fs::create_dir_all(&args.output)?;
    std::fs::write(
        args.output.join("summary.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    Ok(())
}
