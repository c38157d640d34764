//! Door widths from a `bim.json` side file (written by `bimscan map`).
//!
//! Read leniently: every object inside an array named `doors`, anywhere in the file, with a
//! numeric `width_m`, `width` or `overall_width_m` contributes its width. That keeps the
//! planner working across revisions of the bim.json layout; a file without doors is fine
//! (the planner then falls back to `rooms.door_width_m`), a file that is not JSON is an error.

use std::path::Path;

use crate::error::PlanError;

/// All door widths (m) in the bim.json at `path`.
pub fn door_widths(path: &Path) -> Result<Vec<f64>, PlanError> {
    let bad = |reason: String| PlanError::Bim {
        path: path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let mut out = Vec::new();
    collect(&value, false, &mut out);
    if let Some(w) = out
        .iter()
        .find(|w| !(w.is_finite() && **w > 0.0 && **w < 10.0))
    {
        return Err(bad(format!("door width {w} m is not in (0, 10)")));
    }
    Ok(out)
}

fn collect(v: &serde_json::Value, in_doors: bool, out: &mut Vec<f64>) {
    match v {
        serde_json::Value::Object(map) => {
            if in_doors {
                if let Some(w) = ["width_m", "width", "overall_width_m"]
                    .iter()
                    .find_map(|k| map.get(*k).and_then(|x| x.as_f64()))
                {
                    out.push(w);
                }
            }
            for (k, child) in map {
                collect(child, k == "doors", out);
            }
        }
        serde_json::Value::Array(items) => {
            for item in items {
                collect(item, in_doors, out);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_door_widths_at_any_depth() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bim.json");
        std::fs::write(
            &p,
            r#"{"storeys":[{"doors":[{"width_m":0.9},{"width":1.01}]}],"walls":[{"width":3}]}"#,
        )
        .unwrap();
        assert_eq!(door_widths(&p).unwrap(), vec![0.9, 1.01]);
        std::fs::write(&p, "{not json").unwrap();
        assert!(door_widths(&p)
            .unwrap_err()
            .to_string()
            .contains("not JSON"));
        std::fs::write(&p, r#"{"doors":[{"width_m":-1}]}"#).unwrap();
        assert!(door_widths(&p).is_err());
    }
}
