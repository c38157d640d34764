//! The obstacle evidence layer: clamped log-odds per cell plus how long each cell has kept
//! being hit, so that only things that stay put become obstacles.

/// Log-odds update constants and obstacle criteria.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct EvidenceParams {
    /// Added to a cell holding a return off the wall band.
    pub hit: f32,
    /// Removed from a cell a ray passes through.
    pub miss: f32,
    /// Lower clamp (how quickly a cleared cell can come back).
    pub min: f32,
    /// Upper clamp (how quickly an obstacle that moved away disappears).
    pub max: f32,
    /// Log-odds a cell needs to count as an obstacle.
    pub min_evidence: f32,
    /// Seconds between the first and the newest hit of a cell's current positive streak; a
    /// person walking past occupies a cell for a fraction of a second.
    pub min_persistence_s: f64,
}

impl Default for EvidenceParams {
    fn default() -> Self {
        Self {
            hit: 0.85,
            miss: 0.4,
            min: -2.0,
            max: 3.5,
            min_evidence: 1.0,
            min_persistence_s: 1.0,
        }
    }
}

/// Per-cell evidence for obstacles not in the map.
#[derive(Debug, Clone)]
pub struct EvidenceLayer {
    params: EvidenceParams,
    log_odds: Vec<f32>,
    first_hit: Vec<f64>,
    last_hit: Vec<f64>,
    hit_mark: Vec<u32>,
    miss_mark: Vec<u32>,
    beside_mark: Vec<u32>,
    /// A ray has crossed the cell at least once.
    seen_free: Vec<bool>,
    scan_id: u32,
    pending_hits: Vec<usize>,
}

impl EvidenceLayer {
    /// A layer of `cells` cells with no evidence.
    pub fn new(cells: usize, params: EvidenceParams) -> Self {
        Self {
            params,
            log_odds: vec![0.0; cells],
            first_hit: vec![f64::NAN; cells],
            last_hit: vec![f64::NAN; cells],
            hit_mark: vec![0; cells],
            miss_mark: vec![0; cells],
            beside_mark: vec![0; cells],
            seen_free: vec![false; cells],
            scan_id: 0,
            pending_hits: Vec::new(),
        }
    }

    /// The parameters in use.
    pub fn params(&self) -> &EvidenceParams {
        &self.params
    }

    /// Forgets all evidence.
    pub fn reset(&mut self) {
        self.log_odds.fill(0.0);
        self.first_hit.fill(f64::NAN);
        self.last_hit.fill(f64::NAN);
        self.seen_free.fill(false);
    }

    /// Starts one scan's update: each cell gets at most one hit or one miss per scan, and a
    /// hit wins (rays grazing an obstacle's corner must not erase it in the same scan).
    pub fn begin_scan(&mut self) {
        self.scan_id = self.scan_id.wrapping_add(1);
        if self.scan_id == 0 {
            self.hit_mark.fill(0);
            self.miss_mark.fill(0);
            self.beside_mark.fill(0);
            self.scan_id = 1;
        }
        self.pending_hits.clear();
    }

    /// Marks a hit for the current scan (applied in [`Self::end_scan`]).
    pub fn mark_hit(&mut self, cell: usize) {
        if self.hit_mark[cell] != self.scan_id {
            self.hit_mark[cell] = self.scan_id;
            self.pending_hits.push(cell);
        }
    }

    /// Applies a miss now unless the cell is hit or already missed in this scan. Call after
    /// all hits of the scan are marked.
    pub fn miss(&mut self, cell: usize) {
        if self.hit_mark[cell] == self.scan_id || self.miss_mark[cell] == self.scan_id {
            return;
        }
        self.miss_mark[cell] = self.scan_id;
        self.seen_free[cell] = true;
        let p = self.params;
        let l = (self.log_odds[cell] - p.miss).max(p.min);
        self.log_odds[cell] = l;
        if l <= 0.0 {
            self.first_hit[cell] = f64::NAN;
        }
    }

    /// Applies the scan's hits at time `stamp`.
    pub fn end_scan(&mut self, stamp: f64) {
        let p = self.params;
        for &cell in &self.pending_hits {
            let before = self.log_odds[cell];
            self.log_odds[cell] = (before + p.hit).min(p.max);
            if before <= 0.0 || self.first_hit[cell].is_nan() {
                self.first_hit[cell] = stamp;
            }
            self.last_hit[cell] = stamp;
        }
    }

    /// Marks the cell as beside a hit of the current scan.
    pub fn mark_beside_hit(&mut self, cell: usize) {
        self.beside_mark[cell] = self.scan_id;
    }

    /// True when [`Self::mark_beside_hit`] marked the cell in the current scan.
    pub fn beside_hit(&self, cell: usize) -> bool {
        self.beside_mark[cell] == self.scan_id
    }

    /// Log-odds of a cell.
    pub fn log_odds(&self, cell: usize) -> f32 {
        self.log_odds[cell]
    }

    /// True when the cell has enough evidence, held for long enough, to be an obstacle.
    pub fn is_obstacle(&self, cell: usize) -> bool {
        let p = &self.params;
        self.log_odds[cell] >= p.min_evidence
            && self.last_hit[cell] - self.first_hit[cell] >= p.min_persistence_s
    }

    /// First and newest hit time of the cell's current positive streak (NaN when none).
    pub fn hit_span(&self, cell: usize) -> (f64, f64) {
        (self.first_hit[cell], self.last_hit[cell])
    }

    /// True once a ray has crossed the cell (it was seen free at least once).
    pub fn was_seen_free(&self, cell: usize) -> bool {
        self.seen_free[cell]
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.log_odds.len()
    }

    /// True for a layer without cells.
    pub fn is_empty(&self) -> bool {
        self.log_odds.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evidence_rises_clears_and_needs_persistence() {
        let mut l = EvidenceLayer::new(4, EvidenceParams::default());
        for k in 0..3 {
            l.begin_scan();
            l.mark_hit(1);
            l.mark_hit(1);
            l.miss(1); // same scan: the hit wins
            l.end_scan(k as f64 * 0.025);
        }
        // 3 hits: evidence 2.55 but only 50 ms of persistence.
        assert!((l.log_odds(1) - 2.55).abs() < 1e-6);
        assert!(!l.is_obstacle(1));
        for k in 3..60 {
            l.begin_scan();
            l.mark_hit(1);
            l.end_scan(k as f64 * 0.025);
        }
        assert_eq!(l.log_odds(1), 3.5);
        assert!(l.is_obstacle(1));
        // Rays through it take it away again.
        for _ in 0..7 {
            l.begin_scan();
            l.miss(1);
            l.end_scan(2.0);
        }
        assert!(!l.is_obstacle(1));
        for _ in 0..20 {
            l.begin_scan();
            l.miss(1);
            l.end_scan(2.0);
        }
        assert_eq!(l.log_odds(1), -2.0);
    }
}
