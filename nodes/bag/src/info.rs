//! `bimscan bag info`: what `ros2 bag info` shows, plus the integrity check.

use crate::reader::{BagReader, FileSummary, Problem, TopicInfo};
use crate::BagError;
use std::fmt;
use std::path::{Path, PathBuf};

/// Everything `bag info` reports.
#[derive(Debug, Clone)]
pub struct BagInfo {
    /// The path given.
    pub path: PathBuf,
    /// `mcap` (or what metadata.yaml says).
    pub storage: String,
    /// ROS distro from the rosbag2 metadata, if any.
    pub ros_distro: String,
    /// Storage files.
    pub files: Vec<FileSummary>,
    /// Topics.
    pub topics: Vec<TopicInfo>,
    /// Total messages.
    pub message_count: u64,
    /// First and last log time, ns.
    pub time_range: Option<(u64, u64)>,
    /// Everything wrong, from the full check.
    pub problems: Vec<Problem>,
}

impl BagInfo {
    /// True when some problem is damage (not just truncation or a missing QoS entry).
    pub fn has_errors(&self) -> bool {
        self.problems.iter().any(Problem::is_error)
    }
    /// True when a file was cut short (the data before the cut is counted).
    pub fn is_truncated(&self) -> bool {
        self.problems
            .iter()
            .any(|p| matches!(p, Problem::Truncated { .. }))
    }
}

/// Opens a bag, reads its index (or scans it) and runs the full check.
pub fn info(path: impl AsRef<Path>) -> Result<BagInfo, BagError> {
    let r = BagReader::open(path.as_ref())?;
    let problems = r.check();
    let meta = r.metadata();
    Ok(BagInfo {
        path: path.as_ref().to_path_buf(),
        storage: meta.map_or_else(|| "mcap".to_string(), |m| m.storage_identifier.clone()),
        ros_distro: meta.map(|m| m.ros_distro.clone()).unwrap_or_default(),
        files: r.files(),
        topics: r.topics(),
        message_count: r.message_count(),
        time_range: r.time_range(),
        problems,
    })
}

fn human_size(b: u64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b as f64;
    let mut i = 0;
    while v >= 1024.0 && i + 1 < units.len() {
        v /= 1024.0;
        i += 1;
    }
    if i == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", units[i])
    }
}

/// `YYYY-MM-DD hh:mm:ss.nnnnnnnnn UTC (sec.nsec)` of nanoseconds since the epoch.
pub fn format_time(ns: u64) -> String {
    let secs = ns / 1_000_000_000;
    let nsec = ns % 1_000_000_000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // civil_from_days (Howard Hinnant), proleptic Gregorian.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}.{nsec:09} UTC ({secs}.{nsec:09})",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

impl fmt::Display for BagInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<String> = self
            .files
            .iter()
            .map(|x| x.path.display().to_string())
            .collect();
        let names = if names.is_empty() {
            self.path.display().to_string()
        } else {
            names.join("\n                   ")
        };
        writeln!(f, "Files:             {names}")?;
        writeln!(
            f,
            "Bag size:          {}",
            human_size(self.files.iter().map(|x| x.size).sum())
        )?;
        writeln!(f, "Storage id:        {}", self.storage)?;
        if !self.ros_distro.is_empty() {
            writeln!(f, "ROS Distro:        {}", self.ros_distro)?;
        }
        if let Some(x) = self.files.first() {
            writeln!(
                f,
                "Profile:           {}   (library: {})",
                x.profile, x.library
            )?;
        }
        match self.time_range {
            Some((a, b)) => {
                let d = b.saturating_sub(a);
                writeln!(
                    f,
                    "Duration:          {}.{:09}s",
                    d / 1_000_000_000,
                    d % 1_000_000_000
                )?;
                writeln!(f, "Start:             {}", format_time(a))?;
                writeln!(f, "End:               {}", format_time(b))?;
            }
            None => writeln!(f, "Duration:          0s (no messages)")?,
        }
        writeln!(f, "Messages:          {}", self.message_count)?;
        let comp: std::collections::BTreeSet<&str> = self
            .files
            .iter()
            .flat_map(|x| x.compression.iter().map(String::as_str))
            .collect();
        let chunks: usize = self.files.iter().map(|x| x.chunk_count).sum();
        let indexed = self.files.iter().all(|x| x.indexed);
        writeln!(
            f,
            "Chunks:            {chunks} ({}), {}",
            if comp.is_empty() {
                "unchunked".to_string()
            } else {
                comp.into_iter().collect::<Vec<_>>().join(", ")
            },
            if indexed {
                "indexed"
            } else {
                "no index (scanned)"
            }
        )?;
        let width = self.topics.iter().map(|t| t.name.len()).max().unwrap_or(0);
        for (i, t) in self.topics.iter().enumerate() {
            let qos = match crate::qos::parse_yaml(&t.offered_qos_profiles) {
                Ok(p) if !p.is_empty() => p
                    .iter()
                    .map(crate::qos::summary)
                    .collect::<Vec<_>>()
                    .join(", "),
                Ok(_) => "none recorded".to_string(),
                Err(e) => format!("unreadable: {e}"),
            };
            let head = if i == 0 {
                "Topic information: "
            } else {
                "                   "
            };
            writeln!(
                f,
                "{head}Topic: {:width$} | Type: {} | Count: {} | Serialization Format: {} | QoS: {qos}",
                t.name, t.type_name, t.message_count, t.message_encoding
            )?;
        }
        if !self.problems.is_empty() {
            writeln!(f, "Problems:")?;
            for p in &self.problems {
                writeln!(
                    f,
                    "  {}: {p}",
                    if p.is_error() { "error" } else { "warning" }
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn formats_utc_times() {
        assert_eq!(
            super::format_time(0),
            "1970-01-01 00:00:00.000000000 UTC (0.000000000)"
        );
        assert_eq!(
            super::format_time(1_697_521_620_031_724_098),
            "2023-10-17 05:47:00.031724098 UTC (1697521620.031724098)"
        );
    }
}
