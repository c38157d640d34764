//! `bim_inspect MODEL.ifc [REFERENCE_DIR]`: reads a model, prints storeys, element counts and
//! warnings; with a reference folder (`shared/data/ifc/reference/<model>`) it also rasterizes
//! every storey with the default band (0.2-1.8 m, 0.05 m, centre rule) and prints IoU and
//! ±1-cell precision/recall against the reference maps (same metric as compare_maps.py).

use std::path::PathBuf;
use std::time::Instant;

use bimscan_bim::{ElementKind, Model};
use bimscan_maps::grid::nav2::read_map;
use bimscan_maps::grid::raster::{grid_for_extent, rasterize_band, BandInput, Triangle};
use bimscan_maps::grid::OccupancyGrid;

fn occ(g: &OccupancyGrid, x: f64, y: f64) -> bool {
    g.geometry
        .cell_of(x, y)
        .is_some_and(|(c, r)| g.is_occupied(c, r))
}

/// (IoU, precision ±1, recall ±1, reference cells, candidate cells).
fn score(r: &OccupancyGrid, c: &OccupancyGrid) -> (f64, f64, f64, usize, usize) {
    let res = r.geometry.resolution;
    let (rg, cg) = (r.geometry, c.geometry);
    let x0 = rg.origin[0].min(cg.origin[0]);
    let y0 = rg.origin[1].min(cg.origin[1]);
    let x1 =
        (rg.origin[0] + rg.width as f64 * res).max(cg.origin[0] + cg.width as f64 * cg.resolution);
    let y1 = (rg.origin[1] + rg.height as f64 * res)
        .max(cg.origin[1] + cg.height as f64 * cg.resolution);
    let nx = ((x1 - x0) / res).round() as usize;
    let ny = ((y1 - y0) / res).round() as usize;
    let mut a = vec![false; nx * ny];
    let mut b = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (x0 + (i as f64 + 0.5) * res, y0 + (j as f64 + 0.5) * res);
            a[j * nx + i] = occ(r, x, y);
            b[j * nx + i] = occ(c, x, y);
        }
    }
    let near = |m: &[bool], i: usize, j: usize| {
        (j.saturating_sub(1)..=(j + 1).min(ny - 1))
            .any(|jj| (i.saturating_sub(1)..=(i + 1).min(nx - 1)).any(|ii| m[jj * nx + ii]))
    };
    let (mut inter, mut uni, mut tpc, mut tpr) = (0usize, 0usize, 0usize, 0usize);
    for j in 0..ny {
        for i in 0..nx {
            let k = j * nx + i;
            inter += (a[k] && b[k]) as usize;
            uni += (a[k] || b[k]) as usize;
            tpc += (b[k] && near(&a, i, j)) as usize;
            tpr += (a[k] && near(&b, i, j)) as usize;
        }
    }
    let (na, nb) = (
        a.iter().filter(|v| **v).count(),
        b.iter().filter(|v| **v).count(),
    );
    (
        inter as f64 / uni.max(1) as f64,
        tpc as f64 / nb.max(1) as f64,
        tpr as f64 / na.max(1) as f64,
        na,
        nb,
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .ok_or("usage: bim_inspect MODEL.ifc [REFERENCE_DIR]")?,
    );
    let reference = args.next().map(PathBuf::from);
    let t0 = Instant::now();
    let (model, warnings) = Model::open(&path)?;
    let read_s = t0.elapsed().as_secs_f64();
    let info = model.info();
    println!(
        "{}: {} unit {} m, {} entities, {} elements, read {:.3} s",
        info.file_name,
        info.schema,
        info.length_unit_to_m,
        info.entity_count,
        model.elements().len(),
        read_s
    );
    for (i, s) in model.storeys().iter().enumerate() {
        println!(
            "  storey {i}: '{}' z {:.4} (placement {:?}, Elevation {:?})",
            s.name, s.elevation, s.placement_z, s.elevation_attribute
        );
    }
    let meshed = model
        .elements()
        .iter()
        .filter(|e| !e.mesh.is_empty())
        .count();
    println!(
        "  meshed {meshed}, walls {}, doors {}, spaces {}, warnings {}",
        model.walls().count(),
        model.doors().len(),
        model.spaces().len(),
        warnings.len()
    );
    for w in warnings.iter().take(12) {
        println!("  warning: {w}");
    }
    let Some(reference) = reference else {
        return Ok(());
    };
    let soup = |e: &bimscan_bim::Element| e.mesh.triangle_soup().collect::<Vec<Triangle>>();
    let occupying: Vec<Vec<Triangle>> = model
        .meshes(&ElementKind::DEFAULT_OCCUPYING)
        .map(soup)
        .collect();
    let windows: Vec<Vec<Triangle>> = model.meshes(&[ElementKind::Window]).map(soup).collect();
    let doors: Vec<Vec<Triangle>> = model
        .doors()
        .iter()
        .filter_map(|d| {
            let e = &model.elements()[d.element];
            if !e.mesh.is_empty() {
                Some(soup(e))
            } else {
                d.opening
                    .and_then(|o| model.element_by_step_id(o))
                    .filter(|o| !o.mesh.is_empty())
                    .map(soup)
            }
        })
        .collect();
    let kinds = [
        ElementKind::Wall,
        ElementKind::CurtainWall,
        ElementKind::Column,
        ElementKind::Part,
        ElementKind::Door,
        ElementKind::Window,
        ElementKind::Space,
    ];
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for e in model.meshes(&kinds) {
        let (a, b) = e.mesh.bounds().unwrap();
        for k in 0..2 {
            lo[k] = lo[k].min(a[k]);
            hi[k] = hi[k].max(b[k]);
        }
    }
    let geometry = grid_for_extent(lo, hi, 0.05, 1.0)?;
    let ref_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(reference.join("reference.json"))?)?;
    let rg = &ref_json["grid"];
    println!(
        "  grid ours origin {:?} {}x{}; reference origin {} {}x{}",
        geometry.origin, geometry.width, geometry.height, rg["origin"], rg["width"], rg["height"]
    );
    for (i, (s, rs)) in model
        .storeys()
        .iter()
        .zip(ref_json["storeys"].as_array().unwrap())
        .enumerate()
    {
        let t = Instant::now();
        let input = BandInput {
            geometry,
            band: [s.elevation + 0.2, s.elevation + 1.8],
            occupying: occupying.iter().map(|v| v.as_slice()).collect(),
            doors: doors.iter().map(|v| v.as_slice()).collect(),
            windows: windows.iter().map(|v| v.as_slice()).collect(),
            doors_closed: false,
        };
        let raster = rasterize_band(&input)?;
        let dt = t.elapsed().as_secs_f64();
        let stem = rs["file_stem"].as_str().unwrap();
        let r = read_map(&reference.join(format!("{stem}.yaml")))?;
        let (iou, p, rc, na, nb) = score(&r, &raster.grid);
        println!("  {i} {stem}: z {:.3} (ref {}), IoU {iou:.4} P {p:.4} R {rc:.4} ref {na} ours {nb} leak {} ({:.3} s)", s.elevation, rs["z_m"], raster.enclosure_leak, dt);
    }
    Ok(())
}
