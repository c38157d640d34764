//! The obstacle mapper: gate each scan by its wall-hit ratio, integrate the accepted ones.

use bimscan_maps::grid::morphology::{dilate, Element, Mask};
use bimscan_maps::grid::{OccupancyGrid, FREE, OCCUPIED, UNKNOWN};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::blobs::{self, Blob};
use crate::layer::{EvidenceLayer, EvidenceParams};
use crate::raster;
use crate::MapperError;

/// Which cells count as "on the wall" for the gate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum GateBand {
    /// The occupied cells dilated by `wall_band_m`, as in the paper (Fig. 4b).
    Dilated,
    /// Only cells within `wall_band_m` of a wall surface (dilated walls minus their core):
    /// a misplaced scan whose returns land inside a thick wall no longer counts as on the
    /// wall, which doubles the gate's sensitivity to shifts towards walls.
    #[default]
    Surface,
}

/// Everything the mapper can be tuned with (ROS parameters of the node).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MapperParams {
    /// Map frame (REP-105 `map`).
    pub map_frame: String,
    /// Odometry frame.
    pub odom_frame: String,
    /// Robot base frame.
    pub base_frame: String,
    /// Laser frame; empty means the scan header's `frame_id` (Clearpath's ROS 1 stack says
    /// `front_laser`, its ROS 2 stack `lidar2d_0_laser`).
    pub laser_frame: String,
    /// Dilation of the map's occupied cells (m) that forms the wall band.
    pub wall_band_m: f64,
    /// Which band the gate counts returns in.
    pub gate_band: GateBand,
    /// Accept a scan when its wall-hit ratio is at least this.
    pub gate_threshold: f64,
    /// ... and when at least this many returns are valid.
    pub min_valid_returns: usize,
    /// Returns within this distance (m) of a wall surface constrain the pose along the
    /// wall's normal (for the weakest-direction checks below).
    pub near_wall_m: f64,
    /// ... and the returns near walls must constrain every direction by at least this many
    /// returns' worth (smallest eigenvalue of Σ n nᵀ): a scan that sees only walls parallel
    /// to one direction cannot tell a shift along it.
    pub min_constraint: f64,
    /// ... and the wall-hit ratio of the weakest pose direction (x, y, heading: returns
    /// weighted by how much that motion moves them across their wall) must be at least
    /// this: a shift along a direction few walls face, or a turn seen mostly by near
    /// returns, barely lowers the overall ratio but empties that direction's.
    pub direction_threshold: f64,
    /// Returns farther than this (m) are used for the gate but not integrated: their
    /// endpoint error grows with range.
    pub max_integration_range_m: f64,
    /// Rays without a return (inf or beyond `range_max`) clear this far (m); 0 disables.
    pub no_return_clear_m: f64,
    /// Clearing along a ray stops this far (m) before its return: range noise along a
    /// glancing ray must not erase the cell that was really hit (≈ 3σ of the range noise).
    pub clear_margin_m: f64,
    /// Log-odds evidence parameters.
    pub evidence: EvidenceParams,
    /// Obstacle blobs need at least this many seen cells.
    pub min_blob_cells: usize,
    /// The lidar sees an obstacle's near faces only: map-free cells within this distance
    /// (m) of a blob that no ray ever crossed are set unknown in `map_updated`, so that no
    /// station is planned inside the part of the obstacle nobody saw; 0 disables.
    pub unseen_near_obstacle_m: f64,
}

impl Default for MapperParams {
    fn default() -> Self {
        Self {
            map_frame: "map".into(),
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
            laser_frame: String::new(),
            wall_band_m: 0.075,
            gate_band: GateBand::Surface,
            gate_threshold: 0.75,
            min_valid_returns: 100,
            near_wall_m: 0.15,
            min_constraint: 30.0,
            direction_threshold: 0.5,
            max_integration_range_m: 8.0,
            no_return_clear_m: 0.0,
            clear_margin_m: 0.04,
            evidence: EvidenceParams::default(),
            min_blob_cells: 3,
            unseen_near_obstacle_m: 1.0,
        }
    }
}

impl MapperParams {
    /// Checks ranges, naming the first parameter that is out of range.
    pub fn validate(&self) -> Result<(), MapperError> {
        let bad = |name: &str, reason: &str| {
            Err(MapperError::BadParam {
                name: name.into(),
                reason: reason.into(),
            })
        };
        let e = &self.evidence;
        if !(self.wall_band_m.is_finite() && self.wall_band_m >= 0.0 && self.wall_band_m <= 2.0) {
            return bad("wall_band_m", "must be within 0..=2 m");
        }
        if !(0.0..=1.0).contains(&self.gate_threshold) {
            return bad("gate_threshold", "must be within 0..=1");
        }
        if !(self.near_wall_m.is_finite() && self.near_wall_m > 0.0 && self.near_wall_m <= 2.0) {
            return bad("near_wall_m", "must be within (0, 2] m");
        }
        if !(self.min_constraint.is_finite() && self.min_constraint >= 0.0) {
            return bad("min_constraint", "must be a non-negative number");
        }
        if !(0.0..=1.0).contains(&self.direction_threshold) {
            return bad("direction_threshold", "must be within 0..=1");
        }
        if !(self.max_integration_range_m.is_finite() && self.max_integration_range_m > 0.0) {
            return bad("max_integration_range_m", "must be a positive number");
        }
        if !(self.no_return_clear_m.is_finite() && self.no_return_clear_m >= 0.0) {
            return bad("no_return_clear_m", "must be a non-negative number");
        }
        if !(self.clear_margin_m.is_finite() && self.clear_margin_m >= 0.0) {
            return bad("clear_margin_m", "must be a non-negative number");
        }
        if !(e.hit > 0.0 && e.miss > 0.0 && e.hit.is_finite() && e.miss.is_finite()) {
            return bad("evidence.hit/miss", "must be positive numbers");
        }
        if !(e.min < 0.0 && e.max > 0.0 && e.min_evidence > 0.0 && e.min_evidence <= e.max) {
            return bad("evidence", "needs min < 0 < min_evidence <= max");
        }
        if !(e.min_persistence_s.is_finite() && e.min_persistence_s >= 0.0) {
            return bad(
                "evidence.min_persistence_s",
                "must be a non-negative number",
            );
        }
        if !(self.unseen_near_obstacle_m.is_finite()
            && (0.0..=10.0).contains(&self.unseen_near_obstacle_m))
        {
            return bad("unseen_near_obstacle_m", "must be within 0..=10 m");
        }
        if self.min_blob_cells == 0 {
            return bad("min_blob_cells", "must be at least 1");
        }
        for (name, v) in [
            ("map_frame", &self.map_frame),
            ("odom_frame", &self.odom_frame),
            ("base_frame", &self.base_frame),
        ] {
            if v.is_empty() {
                return bad(name, "must not be empty");
            }
        }
        Ok(())
    }
}

/// A laser scan as the mapper needs it (the fields of `sensor_msgs/LaserScan`).
#[derive(Debug, Clone, Copy)]
pub struct Scan<'a> {
    /// Header stamp in seconds.
    pub stamp: f64,
    /// Angle of the first beam (rad, laser frame).
    pub angle_min: f32,
    /// Angle between beams (rad).
    pub angle_increment: f32,
    /// Shortest valid range (m).
    pub range_min: f32,
    /// Longest valid range (m).
    pub range_max: f32,
    /// One range per beam (m); NaN or out of [range_min, range_max] is not a return.
    pub ranges: &'a [f32],
}

/// The gate's verdict on one scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GateResult {
    /// Header stamp in seconds.
    pub stamp: f64,
    /// Returns within the wall band / valid returns not on an established obstacle (0 with
    /// none).
    pub ratio: f64,
    /// Valid returns.
    pub valid: usize,
    /// Returns on the wall band.
    pub on_wall: usize,
    /// Returns' worth of constraint in the weakest direction (see `min_constraint`).
    pub constraint: f64,
    /// Wall-hit ratio of the weakest direction (see `direction_threshold`).
    pub direction_ratio: f64,
    /// True when the scan was integrated.
    pub accepted: bool,
}

/// Counters for diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GateStats {
    /// Scans seen by the gate.
    pub scans: u64,
    /// Scans integrated.
    pub accepted: u64,
    /// Scans rejected by the ratio or by too few valid returns.
    pub rejected: u64,
}

/// The mapper state for one map.
#[derive(Debug, Clone)]
pub struct ObstacleMapper {
    params: MapperParams,
    map: OccupancyGrid,
    /// Cells near or in walls: returns there are walls, never obstacle evidence.
    band: Vec<bool>,
    /// Cells whose returns count as on the wall for the ratio.
    gate_band: Vec<bool>,
    /// Normal of the nearest wall surface for cells within `near_wall_m` of one.
    normals: Vec<Option<[f32; 2]>>,
    layer: EvidenceLayer,
    stats: GateStats,
    endpoints: Vec<(f64, f64, Option<usize>, bool)>,
}

impl ObstacleMapper {
    /// A mapper on `map` (the BIM map in frame `params.map_frame`).
    pub fn new(map: OccupancyGrid, params: MapperParams) -> Result<Self, MapperError> {
        params.validate()?;
        let g = map.geometry;
        if g.is_empty()
            || map.data.len() != g.len()
            || !(g.resolution.is_finite() && g.resolution > 0.0)
        {
            return Err(MapperError::BadMap(format!(
                "{}x{} cells at resolution {} with {} values",
                g.width,
                g.height,
                g.resolution,
                map.data.len()
            )));
        }
        let band = raster::wall_band(&map, params.wall_band_m);
        let gate_band = match params.gate_band {
            GateBand::Dilated => band.clone(),
            GateBand::Surface => raster::wall_surface_band(&map, params.wall_band_m),
        };
        let layer = EvidenceLayer::new(g.len(), params.evidence);
        let normals = raster::wall_normals(&map, params.near_wall_m);
        Ok(Self {
            params,
            map,
            band,
            gate_band,
            normals,
            layer,
            stats: GateStats::default(),
            endpoints: Vec::new(),
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &MapperParams {
        &self.params
    }

    /// The BIM map.
    pub fn map(&self) -> &OccupancyGrid {
        &self.map
    }

    /// True when cell `index` is in the wall band.
    pub fn in_wall_band(&self, index: usize) -> bool {
        self.band[index]
    }

    /// Gate counters.
    pub fn stats(&self) -> GateStats {
        self.stats
    }

    /// The evidence layer (read-only).
    pub fn layer(&self) -> &EvidenceLayer {
        &self.layer
    }

    /// Forgets all obstacle evidence and the counters (the node's reset service).
    pub fn reset(&mut self) {
        self.layer.reset();
        self.stats = GateStats::default();
    }

    /// Gates `scan` taken with the laser at `map_t_laser` and integrates it if accepted.
    pub fn process(
        &mut self,
        scan: &Scan<'_>,
        map_t_laser: &Isometry3<f64>,
    ) -> Result<GateResult, MapperError> {
        if !(scan.angle_increment.is_finite()
            && scan.angle_min.is_finite()
            && scan.range_max.is_finite())
        {
            return Err(MapperError::BadScan(
                "angle_min, angle_increment and range_max must be finite".into(),
            ));
        }
        if !(scan.range_min >= 0.0 && scan.range_max > scan.range_min) {
            return Err(MapperError::BadScan(format!(
                "range_min {} / range_max {} are not an interval",
                scan.range_min, scan.range_max
            )));
        }
        let g = self.map.geometry;
        let origin = map_t_laser.translation.vector;
        let (ox, oy) = (origin.x, origin.y);
        self.endpoints.clear();
        let mut on_wall = 0usize;
        // Σ n nᵀ as [xx, xy, yy] over returns near walls and over those on the band, and
        // the same with the rotation: J Jᵀ with J = [nx, ny, lever × n].
        let (mut near, mut on) = ([0.0f64; 3], [0.0f64; 3]);
        let (mut near3, mut on3) = (Matrix3::<f64>::zeros(), Matrix3::<f64>::zeros());
        let mut explained = 0usize;
        for (k, &r) in scan.ranges.iter().enumerate() {
            let angle = scan.angle_min as f64 + k as f64 * scan.angle_increment as f64;
            let valid = r.is_finite() && r >= scan.range_min && r <= scan.range_max;
            let reach = if valid {
                r as f64
            } else if r.is_infinite() && r > 0.0 || (r.is_finite() && r > scan.range_max) {
                // No return: free space up to range_max (used for clearing only).
                -(scan.range_max as f64)
            } else {
                continue; // NaN or below range_min: nothing known along this beam
            };
            let p = map_t_laser
                * Point3::new(reach.abs() * angle.cos(), reach.abs() * angle.sin(), 0.0);
            let cell = g.cell_of(p.x, p.y).map(|(c, rr)| rr * g.width + c);
            if let (true, Some(i)) = (valid, cell) {
                // A return on an obstacle established so far says nothing about how the
                // scan sits on the walls: it leaves the ratio, so a scan that sees much
                // stacked material is not mistaken for a misplaced one.
                if self.layer.is_obstacle(i) && !self.band[i] {
                    explained += 1;
                }
                let hit = self.gate_band[i];
                on_wall += usize::from(hit);
                if let Some([nx, ny]) = self.normals[i] {
                    let (nx, ny) = (nx as f64, ny as f64);
                    let w = [nx * nx, nx * ny, ny * ny];
                    let j = Vector3::new(nx, ny, (p.x - ox) * ny - (p.y - oy) * nx);
                    let jj = j * j.transpose();
                    near3 += jj;
                    for k in 0..3 {
                        near[k] += w[k];
                        if hit {
                            on[k] += w[k];
                        }
                    }
                    if hit {
                        on3 += jj;
                    }
                }
            }
            self.endpoints.push((p.x, p.y, cell, valid));
        }
        let valid = self.endpoints.iter().filter(|e| e.3).count();
        let judged = valid - explained.min(valid);
        let ratio = if judged == 0 {
            0.0
        } else {
            on_wall as f64 / judged as f64
        };
        let (constraint, _) = raster::weakest_direction(near, on);
        let direction_ratio = raster::weakest_pose_direction(&near3, &on3);
        let accepted = valid >= self.params.min_valid_returns
            && ratio >= self.params.gate_threshold
            && constraint >= self.params.min_constraint
            && direction_ratio >= self.params.direction_threshold;
        self.stats.scans += 1;
        if accepted {
            self.stats.accepted += 1;
            self.integrate(scan.stamp, ox, oy);
        } else {
            self.stats.rejected += 1;
        }
        Ok(GateResult {
            stamp: scan.stamp,
            ratio,
            valid,
            on_wall,
            constraint,
            direction_ratio,
            accepted,
        })
    }

    fn integrate(&mut self, stamp: f64, ox: f64, oy: f64) {
        let g = self.map.geometry;
        let max_r = self.params.max_integration_range_m;
        let clear_r = self.params.no_return_clear_m;
        self.layer.begin_scan();
        for &(x, y, cell, valid) in &self.endpoints {
            if let (true, Some(i)) = (valid, cell) {
                let d = (x - ox).hypot(y - oy);
                if d <= max_r && !self.band[i] {
                    self.layer.mark_hit(i);
                    let (c, r) = (i % g.width, i / g.width);
                    for rr in r.saturating_sub(1)..=(r + 1).min(g.height - 1) {
                        for cc in c.saturating_sub(1)..=(c + 1).min(g.width - 1) {
                            self.layer.mark_beside_hit(rr * g.width + cc);
                        }
                    }
                }
            }
        }
        for (k, &(x, y, _, valid)) in self.endpoints.iter().enumerate() {
            let d = (x - ox).hypot(y - oy);
            let limit = if valid {
                (d - self.glancing_margin(k, x - ox, y - oy, d)).min(max_r)
            } else {
                clear_r.min(d)
            };
            if limit <= 0.0 {
                continue;
            }
            let s = limit / d;
            let (ex, ey) = (ox + (x - ox) * s, oy + (y - oy) * s);
            let layer = &mut self.layer;
            let band = &self.band;
            // A ray shows free what it passes through. Cells are judged by their centre (the
            // grid's meaning of a cell), so a ray clears a cell only when it crosses the disc
            // inscribed in it: a ray grazing a curved or rotated obstacle crosses the free
            // corners of the cells whose centre lies inside it, and must leave them be.
            let (ux, uy) = ((x - ox) / d, (y - oy) / d);
            let core = 0.5 * g.resolution;
            raster::traverse(&g, ox, oy, ex, ey, |i| {
                let [cx, cy] = g.cell_center(i % g.width, i / g.width);
                let off = ((cx - ox) * uy - (cy - oy) * ux).abs();
                // Nor does it clear a cell beside one this scan hit: a ray skimming a
                // surface passes through the edge cells of the surface it hits (a base
                // turning in place next to an obstacle sweeps its edge for seconds).
                if off < core && !band[i] && !layer.beside_hit(i) {
                    layer.miss(i);
                }
                true
            });
        }
        self.layer.end_scan(stamp);
    }

    /// How far before return `k` its ray stops clearing. A ray meeting a surface at a
    /// glancing angle runs inside the surface's cells for `margin / sin(angle)` before its
    /// return (pose noise moves the surface across the ray), so the margin grows with
    /// 1/sin of the angle between the ray and the surface, estimated from the neighbouring
    /// returns; capped at 10 margins.
    fn glancing_margin(&self, k: usize, rx: f64, ry: f64, d: f64) -> f64 {
        let m = self.params.clear_margin_m;
        let (Some(a), Some(b)) = (
            k.checked_sub(1).and_then(|j| self.endpoints.get(j)),
            self.endpoints.get(k + 1),
        ) else {
            return m;
        };
        if !(a.3 && b.3) {
            return m;
        }
        let (tx, ty) = (b.0 - a.0, b.1 - a.1);
        let t = tx.hypot(ty);
        // Neighbours on different surfaces (an edge) say nothing about this one.
        if t < 1e-9 || t > 0.1 + 0.02 * d {
            return m;
        }
        let sin = ((rx * ty - ry * tx) / (d * t)).abs();
        m / sin.max(0.1)
    }

    /// Cells currently judged obstacles (before blob filtering).
    pub fn obstacle_cells(&self) -> Vec<bool> {
        (0..self.layer.len())
            .map(|i| !self.band[i] && self.layer.is_obstacle(i))
            .collect()
    }

    /// Obstacle blobs of at least `min_blob_cells` cells, enclosed holes filled.
    pub fn blobs(&self) -> Vec<Blob> {
        blobs::extract(
            &self.map.geometry,
            &self.obstacle_cells(),
            self.params.min_blob_cells,
        )
    }

    /// The BIM map with the blobs' cells (seen and enclosed) set occupied and the free cells
    /// near them that no ray crossed set unknown (`unseen_near_obstacle_m`); same grid.
    pub fn map_updated(&self) -> (OccupancyGrid, Vec<Blob>) {
        let blobs = self.blobs();
        let mut out = self.map.clone();
        for b in &blobs {
            for &i in b.cells.iter().chain(b.filled.iter()) {
                out.data[i] = OCCUPIED;
            }
        }
        if self.params.unseen_near_obstacle_m > 0.0 {
            let g = &self.map.geometry;
            let mut seen = Mask::new(g.width, g.height);
            for &i in blobs.iter().flat_map(|b| b.cells.iter()) {
                seen.data[i] = true;
            }
            let near = dilate(
                &seen,
                Element::disc_m(self.params.unseen_near_obstacle_m, g.resolution),
            );
            for (j, v) in out.data.iter_mut().enumerate() {
                if near.data[j] && *v == FREE && !self.layer.was_seen_free(j) {
                    *v = UNKNOWN;
                }
            }
        }
        (out, blobs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_core::pose::planar;
    use bimscan_maps::grid::GridGeometry;

    /// A 4 x 4 m room at 5 cm: wall cells on the border, inner faces at 0.05 and 3.95 m.
    fn room() -> OccupancyGrid {
        let g = GridGeometry {
            width: 80,
            height: 80,
            resolution: 0.05,
            origin: [0.0, 0.0],
        };
        let mut m = OccupancyGrid::filled(g, FREE);
        for k in 0..80 {
            for (c, r) in [(k, 0), (k, 79), (0, k), (79, k)] {
                m.set(c, r, OCCUPIED);
            }
        }
        m
    }

    /// Exact ranges from `(x, y)` heading `yaw` to the room's inner faces, 0.25° beams.
    fn ranges(x: f64, y: f64, yaw: f64) -> Vec<f32> {
        (0..1081)
            .map(|k| {
                let a = yaw - 135f64.to_radians() + k as f64 * 0.25f64.to_radians();
                let (c, s) = (a.cos(), a.sin());
                let mut t = f64::INFINITY;
                for (d, p, lo, hi) in [(c, x, 0.05, 3.95), (s, y, 0.05, 3.95)] {
                    if d.abs() > 1e-12 {
                        for face in [lo, hi] {
                            let tt = (face - p) / d;
                            if tt > 0.0 {
                                t = t.min(tt);
                            }
                        }
                    }
                }
                t as f32
            })
            .collect()
    }

    fn scan(r: &[f32]) -> Scan<'_> {
        Scan {
            stamp: 1.0,
            angle_min: -135f32.to_radians(),
            angle_increment: 0.25f32.to_radians(),
            range_min: 0.06,
            range_max: 10.0,
            ranges: r,
        }
    }

    #[test]
    fn bad_parameters_maps_and_scans_are_named() {
        let p = MapperParams {
            direction_threshold: 1.5,
            ..MapperParams::default()
        };
        let e = ObstacleMapper::new(room(), p).unwrap_err().to_string();
        assert!(e.contains("direction_threshold"), "{e}");
        let p = MapperParams {
            near_wall_m: 0.0,
            ..MapperParams::default()
        };
        let e = ObstacleMapper::new(room(), p).unwrap_err().to_string();
        assert!(e.contains("near_wall_m"), "{e}");
        let mut empty = room();
        empty.data.pop();
        assert!(matches!(
            ObstacleMapper::new(empty, MapperParams::default()),
            Err(MapperError::BadMap(_))
        ));
        let mut m = ObstacleMapper::new(room(), MapperParams::default()).unwrap();
        let r = ranges(2.0, 2.0, 0.0);
        let mut s = scan(&r);
        s.angle_increment = f32::NAN;
        assert!(matches!(
            m.process(&s, &planar(2.0, 2.0, 0.0)),
            Err(MapperError::BadScan(_))
        ));
        let mut s = scan(&r);
        s.range_min = 20.0;
        let e = m
            .process(&s, &planar(2.0, 2.0, 0.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("range_min"), "{e}");
        // No valid return: judged, not accepted, nothing integrated.
        let nan = vec![f32::NAN; 1081];
        let g = m.process(&scan(&nan), &planar(2.0, 2.0, 0.0)).unwrap();
        assert!(!g.accepted && g.valid == 0 && g.ratio == 0.0);
        assert_eq!(m.stats().rejected, 1);
    }

    #[test]
    fn a_well_placed_scan_passes_and_shifted_or_turned_ones_do_not() {
        let mut m = ObstacleMapper::new(room(), MapperParams::default()).unwrap();
        let r = ranges(1.6, 2.3, 0.4);
        let good = m.process(&scan(&r), &planar(1.6, 2.3, 0.4)).unwrap();
        assert!(good.accepted, "{good:?}");
        assert!(good.ratio > 0.95 && good.direction_ratio > 0.9, "{good:?}");
        assert!(good.constraint > 100.0, "{good:?}");
        // The same scan placed 10 cm off along x, or 3° off: refused.
        let shifted = m.process(&scan(&r), &planar(1.7, 2.3, 0.4)).unwrap();
        assert!(!shifted.accepted, "{shifted:?}");
        assert!(shifted.direction_ratio < 0.5, "{shifted:?}");
        let turned = m
            .process(&scan(&r), &planar(1.6, 2.3, 0.4 + 3f64.to_radians()))
            .unwrap();
        assert!(!turned.accepted, "{turned:?}");
        // Nothing but walls was seen: no obstacle evidence.
        assert!(m.blobs().is_empty());
    }

    /// Ranges of [`ranges`] with an axis-aligned box `[x0, x1] x [y0, y1]` in the room.
    fn ranges_with_box(x: f64, y: f64, yaw: f64, b: [f64; 4]) -> Vec<f32> {
        let mut r = ranges(x, y, yaw);
        for (k, range) in r.iter_mut().enumerate() {
            let a = yaw - 135f64.to_radians() + k as f64 * 0.25f64.to_radians();
            let (c, s) = (a.cos(), a.sin());
            // Slab test.
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for (d, p, lo, hi) in [(c, x, b[0], b[1]), (s, y, b[2], b[3])] {
                if d.abs() < 1e-12 {
                    if p < lo || p > hi {
                        t0 = f64::INFINITY;
                    }
                } else {
                    let (ta, tb) = ((lo - p) / d, (hi - p) / d);
                    t0 = t0.max(ta.min(tb));
                    t1 = t1.min(ta.max(tb));
                }
            }
            if t0 <= t1 && t0 > 0.0 && (t0 as f32) < *range {
                *range = t0 as f32;
            }
        }
        r
    }

    #[test]
    fn the_unseen_back_of_an_obstacle_is_unknown_not_free() {
        let run = |unseen: f64| {
            let p = MapperParams {
                unseen_near_obstacle_m: unseen,
                ..MapperParams::default()
            };
            let mut m = ObstacleMapper::new(room(), p).unwrap();
            let b = [2.5, 3.0, 1.5, 2.5];
            let r = ranges_with_box(1.0, 2.0, 0.0, b);
            for k in 0..80 {
                let s = Scan {
                    stamp: k as f64 * 0.025,
                    ..scan(&r)
                };
                assert!(m.process(&s, &planar(1.0, 2.0, 0.0)).unwrap().accepted);
            }
            m.map_updated().0
        };
        let at = |m: &OccupancyGrid, x: f64, y: f64| {
            let (c, r) = m.geometry.cell_of(x, y).unwrap();
            m.data[r * m.geometry.width + c]
        };
        let m = run(1.0);
        assert_eq!(at(&m, 2.52, 2.0), OCCUPIED, "the seen face");
        assert_eq!(at(&m, 2.0, 2.0), FREE, "in front, crossed by rays");
        assert_eq!(at(&m, 2.75, 2.0), UNKNOWN, "inside, never seen");
        assert_eq!(at(&m, 3.3, 2.0), UNKNOWN, "behind, never seen");
        assert_eq!(at(&m, 3.3, 0.8), FREE, "beside, seen past the box");
        assert_eq!(at(&m, 3.8, 3.8), FREE, "far from the box");
        let off = run(0.0);
        assert_eq!(at(&off, 2.75, 2.0), FREE, "disabled: the BIM's free");
        assert_eq!(at(&off, 2.52, 2.0), OCCUPIED);
    }
}
