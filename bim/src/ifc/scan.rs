//! First pass over the STEP text: header checks, every record's id, class and line.

use std::collections::HashMap;

use ifc_lite_core::{EntityScanner, IfcType};

use crate::error::{BimError, Warning, WarningKind};

/// One entity record of the DATA section.
pub(crate) struct Record {
    /// STEP id.
    pub id: u32,
    /// Keyword as written, upper-cased.
    pub keyword: String,
    /// Schema class (`Unknown` for keywords the schema lacks).
    pub ifc_type: IfcType,
    /// Byte span of the record.
    pub start: usize,
    pub end: usize,
    /// 1-based line of the record start.
    pub line: usize,
}

/// All records plus header facts.
pub(crate) struct Scan {
    pub records: Vec<Record>,
    pub schema: String,
    by_id: HashMap<u32, usize>,
}

impl Scan {
    pub fn new(
        bytes: &[u8],
        file_name: &str,
        warnings: &mut Vec<Warning>,
    ) -> Result<Scan, BimError> {
        let not_step = |reason: &str| BimError::NotStep {
            path: file_name.into(),
            reason: reason.into(),
        };
        let head = &bytes[..bytes.len().min(4096)];
        let head_text = String::from_utf8_lossy(head);
        let trimmed = head_text.trim_start_matches('\u{feff}').trim_start();
        if !trimmed.starts_with("ISO-10303-21") {
            return Err(not_step("it does not start with ISO-10303-21;"));
        }
        let Some(data_at) = find(bytes, b"DATA;") else {
            return Err(not_step("no DATA; section"));
        };
        let schema = header_schema(&bytes[..data_at]).unwrap_or_default();
        if schema.is_empty() {
            warnings.push(Warning {
                kind: WarningKind::Malformed,
                entity: None,
                line: None,
                class: None,
                message: "header has no FILE_SCHEMA; reading with the IFC4 superset".into(),
            });
        }

        let line_starts: Vec<usize> = std::iter::once(0)
            .chain(
                bytes
                    .iter()
                    .enumerate()
                    .filter(|(_, &b)| b == b'\n')
                    .map(|(i, _)| i + 1),
            )
            .collect();
        let line_of = |offset: usize| line_starts.partition_point(|&s| s <= offset);

        let mut records: Vec<Record> = Vec::new();
        let mut by_id: HashMap<u32, usize> = HashMap::new();
        let mut unknown: HashMap<String, (u32, usize, usize)> = HashMap::new();
        let mut scanner = EntityScanner::new(bytes);
        while let Some((id, keyword, start, end)) = scanner.next_entity() {
            let keyword = keyword.to_ascii_uppercase();
            let line = line_of(start);
            let ifc_type = IfcType::from_str(&keyword);
            if matches!(ifc_type, IfcType::Unknown(_)) {
                let e = unknown.entry(keyword.clone()).or_insert((id, line, 0));
                e.2 += 1;
            } else if ifc_type.is_abstract() {
                warnings.push(Warning {
                    kind: WarningKind::AbstractEntity,
                    entity: Some(id),
                    line: Some(line),
                    class: Some(keyword.clone()),
                    message: "abstract entity instantiated; kept as data, not as an element".into(),
                });
            }
            if let Some(&prev) = by_id.get(&id) {
                warnings.push(Warning {
                    kind: WarningKind::Malformed,
                    entity: Some(id),
                    line: Some(line),
                    class: Some(keyword.clone()),
                    message: format!(
                        "duplicate id #{id} (first on line {}); the later record wins",
                        records[prev].line
                    ),
                });
            }
            by_id.insert(id, records.len());
            records.push(Record {
                id,
                keyword,
                ifc_type,
                start,
                end,
                line,
            });
        }
        let mut unknown: Vec<_> = unknown.into_iter().collect();
        unknown.sort_by_key(|(_, (_, line, _))| *line);
        for (keyword, (id, line, count)) in unknown {
            warnings.push(Warning {
                kind: WarningKind::UnknownEntity,
                entity: Some(id),
                line: Some(line),
                class: Some(keyword),
                message: format!(
                    "entity keyword not in the IFC schema ({count} record(s)); ignored"
                ),
            });
        }
        if records.is_empty() {
            return Err(BimError::Empty {
                path: file_name.into(),
                reason: "DATA section holds no entity".into(),
            });
        }
        // Truncation: the last record must be closed and the file must end properly.
        let tail_start = bytes.len().saturating_sub(256);
        let tail = String::from_utf8_lossy(&bytes[tail_start..]);
        if !tail.contains("END-ISO-10303-21") {
            let last = records.last().map(|r| (r.id, r.line));
            warnings.push(Warning {
                kind: WarningKind::Truncated,
                entity: last.map(|l| l.0),
                line: Some(line_starts.len()),
                class: None,
                message: format!(
                    "file ends without END-ISO-10303-21; (truncated?) after {} record(s); reading what is complete",
                    records.len()
                ),
            });
        }
        Ok(Scan {
            records,
            schema,
            by_id,
        })
    }

    /// The record with STEP id `id`.
    pub fn record(&self, id: u32) -> Option<&Record> {
        self.by_id.get(&id).map(|&i| &self.records[i])
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// `FILE_SCHEMA(('IFC2X3'))` -> `IFC2X3`.
fn header_schema(header: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(header);
    let at = text.find("FILE_SCHEMA")?;
    let rest = &text[at..];
    let q0 = rest.find('\'')?;
    let q1 = rest[q0 + 1..].find('\'')?;
    Some(rest[q0 + 1..q0 + 1 + q1].trim().to_string())
}
