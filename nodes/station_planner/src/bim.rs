//! Door widths from a `bim.json` (written by `bimscan map`), read as
//! [`bimscan_bim::export::BimJson`]. A storey without doors is fine (the planner then falls
//! back to `rooms.door_width_m`); a file that is not a bim.json is an error.

use std::path::Path;

use bimscan_bim::export::BimJson;

use crate::error::PlanError;

/// The widths (m) of the doors in the bim.json at `path` that have one.
pub fn door_widths(path: &Path) -> Result<Vec<f64>, PlanError> {
    let bad = |reason: String| PlanError::Bim {
        path: path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let bim: BimJson =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a bim.json: {e}")))?;
    let out: Vec<f64> = bim.doors.iter().filter_map(|d| d.width).collect();
    if let Some(w) = out
        .iter()
        .find(|w| !(w.is_finite() && **w > 0.0 && **w < 10.0))
    {
        return Err(bad(format!("door width {w} m is not in (0, 10)")));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_bim::export::bim_json;
    use bimscan_bim::Model;

    #[test]
    fn reads_the_door_widths_bimscan_map_writes() {
        let ifc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bim/models/demo_site.ifc");
        let (model, _) = Model::open(&ifc).expect("demo_site.ifc reads");
        let mut bim = bim_json(&model, 0, [0.2, 1.8]);
        let want: Vec<f64> = bim.doors.iter().filter_map(|d| d.width).collect();
        assert_eq!(want.len(), 5, "the demo site has five doors");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bim.json");
        std::fs::write(&p, serde_json::to_string(&bim).unwrap()).unwrap();
        assert_eq!(door_widths(&p).unwrap(), want);

        bim.doors[0].width = Some(-1.0);
        std::fs::write(&p, serde_json::to_string(&bim).unwrap()).unwrap();
        let e = door_widths(&p).unwrap_err().to_string();
        assert!(e.contains("-1") && e.contains("(0, 10)"), "{e}");

        std::fs::write(&p, "{not json").unwrap();
        let e = door_widths(&p).unwrap_err().to_string();
        assert!(e.contains("not a bim.json"), "{e}");
        // Door lists of some other layout are not a bim.json either.
        std::fs::write(&p, r#"{"storeys":[{"doors":[{"width_m":0.9}]}]}"#).unwrap();
        assert!(door_widths(&p).is_err());
    }
}
