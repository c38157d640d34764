//! As-built IFC: a copy of a design model with walls moved to where a scan found them.
//!
//! Works on the STEP text itself so that every entity not involved stays byte-identical: for
//! each corrected wall, its IfcLocalPlacement record is rewritten to point at a new
//! IfcAxis2Placement3D whose location is shifted by the correction (expressed in the frame of
//! the placement it is relative to, and in the file's length unit); openings and doors placed
//! relative to the wall move with it. When the wall shares its IfcLocalPlacement with another
//! product, the wall gets a new IfcLocalPlacement instead. New records are appended at the end
//! of the DATA section with fresh ids.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

/// What can go wrong while writing an as-built IFC.
#[derive(Debug, thiserror::Error)]
pub enum AsBuiltError {
    /// The text has no `DATA;` ... `ENDSEC;` section.
    #[error("no DATA section in the IFC text")]
    NoDataSection,
    /// A record could not be parsed.
    #[error("entity #{id} (line {line}): {message}")]
    Parse {
        /// Entity id (0 when unknown).
        id: u64,
        /// 1-based line of the record.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The model's length unit could not be determined.
    #[error("length unit: {0}")]
    Unit(String),
}

/// A rigid shift of one wall.
#[derive(Debug, Clone, PartialEq)]
pub struct WallCorrection {
    /// GlobalId of the wall.
    pub global_id: String,
    /// World translation in metres (e.g. the face normal times the measured offset).
    pub translation: [f64; 3],
}

/// What was done.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AsBuiltReport {
    /// GlobalIds moved.
    pub corrected: Vec<String>,
    /// GlobalIds not moved, with the reason.
    pub skipped: Vec<(String, String)>,
}

#[derive(Debug, Clone, PartialEq)]
enum Arg {
    Ref(u64),
    Num(f64),
    Str(String),
    Other,
    List(Vec<Arg>),
}

struct Record {
    start: usize,
    end: usize, // one past the ';'
    line: usize,
    name: String,
    args_text: String,
}

/// Splits the DATA section into records `#id=NAME(args);`.
fn records(text: &str) -> Result<(HashMap<u64, Record>, usize), AsBuiltError> {
    let data = text.find("DATA;").ok_or(AsBuiltError::NoDataSection)? + 5;
    let bytes = text.as_bytes();
    let mut map = HashMap::new();
    let mut i = data;
    let mut line = 1 + text[..data].matches('\n').count();
    loop {
        // Skip whitespace and comments.
        while i < bytes.len() {
            if bytes[i] == b'\n' {
                line += 1;
                i += 1;
            } else if bytes[i].is_ascii_whitespace() {
                i += 1;
            } else if text[i..].starts_with("/*") {
                let close = text[i..]
                    .find("*/")
                    .map(|k| i + k + 2)
                    .unwrap_or(bytes.len());
                line += text[i..close].matches('\n').count();
                i = close;
            } else {
                break;
            }
        }
        if i >= bytes.len() {
            return Err(AsBuiltError::NoDataSection);
        }
        if text[i..].starts_with("ENDSEC;") {
            return Ok((map, i));
        }
        let start = i;
        let start_line = line;
        let mut in_str = false;
        while i < bytes.len() {
            let c = bytes[i];
            if c == b'\n' {
                line += 1;
            }
            if in_str {
                if c == b'\'' {
                    if bytes.get(i + 1) == Some(&b'\'') {
                        i += 1;
                    } else {
                        in_str = false;
                    }
                }
            } else if c == b'\'' {
                in_str = true;
            } else if c == b';' {
                break;
            }
            i += 1;
        }
        if i >= bytes.len() {
            return Err(AsBuiltError::Parse {
                id: 0,
                line: start_line,
                message: "record without ';' before end of file".into(),
            });
        }
        let rec = &text[start..i];
        i += 1;
        let bad = |m: &str| AsBuiltError::Parse {
            id: 0,
            line: start_line,
            message: m.to_string(),
        };
        let rest = rec
            .strip_prefix('#')
            .ok_or_else(|| bad("record does not start with '#'"))?;
        let eq = rest.find('=').ok_or_else(|| bad("no '=' in record"))?;
        let id: u64 = rest[..eq]
            .trim()
            .parse()
            .map_err(|_| bad("bad entity id"))?;
        let body = rest[eq + 1..].trim();
        let open = body.find('(').ok_or_else(|| bad("no '(' in record"))?;
        let name = body[..open].trim().to_ascii_uppercase();
        let args_text = body[open..].to_string();
        map.insert(
            id,
            Record {
                start,
                end: i,
                line: start_line,
                name,
                args_text,
            },
        );
    }
}

/// Parses `( ... )` into arguments.
fn parse_args(s: &str) -> Option<Vec<Arg>> {
    let b = s.as_bytes();
    let mut pos = 0;
    let v = parse_list(b, &mut pos)?;
    match v {
        Arg::List(items) => Some(items),
        _ => None,
    }
}

fn parse_list(b: &[u8], pos: &mut usize) -> Option<Arg> {
    skip_ws(b, pos);
    if b.get(*pos) != Some(&b'(') {
        return None;
    }
    *pos += 1;
    let mut items = Vec::new();
    loop {
        skip_ws(b, pos);
        match b.get(*pos)? {
            b')' => {
                *pos += 1;
                return Some(Arg::List(items));
            }
            b',' => {
                *pos += 1;
            }
            _ => items.push(parse_value(b, pos)?),
        }
    }
}

fn skip_ws(b: &[u8], pos: &mut usize) {
    while *pos < b.len() && b[*pos].is_ascii_whitespace() {
        *pos += 1;
    }
}

fn parse_value(b: &[u8], pos: &mut usize) -> Option<Arg> {
    skip_ws(b, pos);
    let c = *b.get(*pos)?;
    match c {
        b'(' => parse_list(b, pos),
        b'#' => {
            *pos += 1;
            let s = *pos;
            while *pos < b.len() && b[*pos].is_ascii_digit() {
                *pos += 1;
            }
            std::str::from_utf8(&b[s..*pos])
                .ok()?
                .parse()
                .ok()
                .map(Arg::Ref)
        }
        b'\'' => {
            *pos += 1;
            let mut out = Vec::new();
            loop {
                let c = *b.get(*pos)?;
                *pos += 1;
                if c == b'\'' {
                    if b.get(*pos) == Some(&b'\'') {
                        out.push(b'\'');
                        *pos += 1;
                    } else {
                        break;
                    }
                } else {
                    out.push(c);
                }
            }
            Some(Arg::Str(String::from_utf8_lossy(&out).into_owned()))
        }
        b'-' | b'+' | b'0'..=b'9' | b'.'
            if c != b'.' || b.get(*pos + 1).is_some_and(|d| d.is_ascii_digit()) =>
        {
            let s = *pos;
            *pos += 1;
            while *pos < b.len()
                && (b[*pos].is_ascii_digit() || matches!(b[*pos], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                *pos += 1;
            }
            std::str::from_utf8(&b[s..*pos])
                .ok()?
                .parse()
                .ok()
                .map(Arg::Num)
        }
        _ => {
            // $, *, .ENUM., or TYPED(value): skip to the next ',' or ')' at this level.
            let mut depth = 0i32;
            while *pos < b.len() {
                match b[*pos] {
                    b'(' => depth += 1,
                    b')' if depth == 0 => break,
                    b')' => depth -= 1,
                    b',' if depth == 0 => break,
                    b'\'' => {
                        *pos += 1;
                        while *pos < b.len() && b[*pos] != b'\'' {
                            *pos += 1;
                        }
                    }
                    _ => {}
                }
                *pos += 1;
            }
            Some(Arg::Other)
        }
    }
}

/// Splits the top-level arguments of `( ... )` as raw text (to copy them verbatim).
fn raw_args(s: &str) -> Vec<String> {
    let inner = s
        .trim()
        .strip_prefix('(')
        .and_then(|x| x.strip_suffix(')'))
        .unwrap_or(s);
    let mut out = Vec::new();
    let (mut depth, mut in_str, mut cur) = (0i32, false, String::new());
    for c in inner.chars() {
        if in_str {
            cur.push(c);
            if c == '\'' {
                in_str = false; // a doubled quote re-enters on the next char
            }
            continue;
        }
        match c {
            '\'' => {
                in_str = true;
                cur.push(c);
            }
            '(' => {
                depth += 1;
                cur.push(c);
            }
            ')' => {
                depth -= 1;
                cur.push(c);
            }
            ',' if depth == 0 => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out.into_iter().map(|a| a.trim().to_string()).collect()
}

struct Model<'a> {
    recs: &'a HashMap<u64, Record>,
}

impl Model<'_> {
    fn args(&self, id: u64) -> Result<(&Record, Vec<Arg>), AsBuiltError> {
        let r = self.recs.get(&id).ok_or(AsBuiltError::Parse {
            id,
            line: 0,
            message: "referenced entity does not exist".into(),
        })?;
        let a = parse_args(&r.args_text).ok_or(AsBuiltError::Parse {
            id,
            line: r.line,
            message: "cannot parse the arguments".into(),
        })?;
        Ok((r, a))
    }

    fn vec3(&self, id: u64, default: [f64; 3]) -> Result<Vector3<f64>, AsBuiltError> {
        let (r, a) = self.args(id)?;
        match a.first() {
            Some(Arg::List(v)) => {
                let mut out = Vector3::from(default);
                for (k, x) in v.iter().take(3).enumerate() {
                    match x {
                        Arg::Num(n) => out[k] = *n,
                        _ => {
                            return Err(AsBuiltError::Parse {
                                id,
                                line: r.line,
                                message: "coordinate is not a number".into(),
                            })
                        }
                    }
                }
                if v.len() == 2 {
                    out[2] = 0.0;
                }
                Ok(out)
            }
            _ => Err(AsBuiltError::Parse {
                id,
                line: r.line,
                message: "expected a coordinate list".into(),
            }),
        }
    }

    /// Rotation of an IfcAxis2Placement3D.
    fn axis_rotation(&self, id: u64) -> Result<Matrix3<f64>, AsBuiltError> {
        let (r, a) = self.args(id)?;
        if r.name != "IFCAXIS2PLACEMENT3D" {
            return Err(AsBuiltError::Parse {
                id,
                line: r.line,
                message: format!("{} is not an IfcAxis2Placement3D", r.name),
            });
        }
        let z = match a.get(1) {
            Some(Arg::Ref(d)) => self.vec3(*d, [0.0, 0.0, 1.0])?.normalize(),
            _ => Vector3::z(),
        };
        let x0 = match a.get(2) {
            Some(Arg::Ref(d)) => self.vec3(*d, [1.0, 0.0, 0.0])?,
            _ => Vector3::x(),
        };
        let mut x = x0 - z * z.dot(&x0);
        if x.norm() < 1e-9 {
            x = if z.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            x -= z * z.dot(&x);
        }
        let x = x.normalize();
        let y = z.cross(&x);
        Ok(Matrix3::from_columns(&[x, y, z]))
    }

    /// World rotation of an IfcLocalPlacement chain.
    fn world_rotation(&self, placement: u64, depth: usize) -> Result<Matrix3<f64>, AsBuiltError> {
        if depth > 64 {
            return Err(AsBuiltError::Parse {
                id: placement,
                line: 0,
                message: "placement chain is cyclic or deeper than 64".into(),
            });
        }
        let (r, a) = self.args(placement)?;
        if r.name != "IFCLOCALPLACEMENT" {
            return Err(AsBuiltError::Parse {
                id: placement,
                line: r.line,
                message: format!("{} is not an IfcLocalPlacement", r.name),
            });
        }
        let parent = match a.first() {
            Some(Arg::Ref(p)) => self.world_rotation(*p, depth + 1)?,
            _ => Matrix3::identity(),
        };
        let local = match a.get(1) {
            Some(Arg::Ref(ax)) => self.axis_rotation(*ax)?,
            _ => Matrix3::identity(),
        };
        Ok(parent * local)
    }

    /// Metres per file length unit.
    fn length_unit(&self) -> Result<f64, AsBuiltError> {
        let assignment = self
            .recs
            .iter()
            .find(|(_, r)| r.name == "IFCUNITASSIGNMENT");
        let Some((&aid, _)) = assignment else {
            return Ok(1.0);
        };
        let (_, a) = self.args(aid)?;
        let Some(Arg::List(units)) = a.first() else {
            return Err(AsBuiltError::Unit("IfcUnitAssignment without units".into()));
        };
        for u in units {
            let Arg::Ref(uid) = u else { continue };
            let Some(rec) = self.recs.get(uid) else {
                continue;
            };
            if !rec.args_text.contains(".LENGTHUNIT.") {
                continue;
            }
            return match rec.name.as_str() {
                "IFCSIUNIT" => {
                    let raw = raw_args(&rec.args_text);
                    let prefix = raw.get(2).map(String::as_str).unwrap_or("$");
                    Ok(match prefix {
                        "$" => 1.0,
                        ".MILLI." => 1e-3,
                        ".CENTI." => 1e-2,
                        ".DECI." => 1e-1,
                        ".KILO." => 1e3,
                        p => {
                            return Err(AsBuiltError::Unit(format!(
                                "SI prefix {p} on the length unit"
                            )))
                        }
                    })
                }
                "IFCCONVERSIONBASEDUNIT" => {
                    let (_, a) = self.args(*uid)?;
                    let Some(Arg::Ref(m)) = a.get(3) else {
                        return Err(AsBuiltError::Unit(
                            "conversion-based unit without factor".into(),
                        ));
                    };
                    let rec_m = self
                        .recs
                        .get(m)
                        .ok_or_else(|| AsBuiltError::Unit("missing IfcMeasureWithUnit".into()))?;
                    let raw = raw_args(&rec_m.args_text);
                    let v = raw
                        .first()
                        .and_then(|s| s.split(['(', ')']).nth(1))
                        .and_then(|s| s.trim().parse::<f64>().ok());
                    v.ok_or_else(|| {
                        AsBuiltError::Unit(format!(
                            "cannot read conversion factor '{}'",
                            rec_m.args_text
                        ))
                    })
                }
                n => Err(AsBuiltError::Unit(format!("{n} as length unit"))),
            };
        }
        Ok(1.0)
    }
}

fn fmt_real(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') {
        s.replace('e', "E")
    } else {
        format!("{s}.")
    }
}

/// Applies `corrections` to the STEP text of a design model.
pub fn correct_walls(
    text: &str,
    corrections: &[WallCorrection],
) -> Result<(String, AsBuiltReport), AsBuiltError> {
    let (recs, endsec) = records(text)?;
    let model = Model { recs: &recs };
    let unit = model.length_unit()?;
    let mut next_id = recs.keys().max().copied().unwrap_or(0) + 1;
    let mut by_guid: HashMap<String, u64> = HashMap::new();
    let mut placement_users: HashMap<u64, usize> = HashMap::new();
    for (&id, r) in &recs {
        if !r.name.starts_with("IFC") || r.name == "IFCLOCALPLACEMENT" {
            continue;
        }
        if let Some(args) = parse_args(&r.args_text) {
            if let Some(Arg::Str(g)) = args.first() {
                if r.name.starts_with("IFCWALL") {
                    by_guid.insert(g.clone(), id);
                }
                if let Some(Arg::Ref(p)) = args.get(5) {
                    if recs.get(p).is_some_and(|pr| pr.name == "IFCLOCALPLACEMENT") {
                        *placement_users.entry(*p).or_default() += 1;
                    }
                }
            }
        }
    }
    let mut replaced: HashMap<u64, String> = HashMap::new(); // record id -> new record text
    let mut appended = String::new();
    let mut report = AsBuiltReport::default();
    for c in corrections {
        let Some(&wall) = by_guid.get(&c.global_id) else {
            report
                .skipped
                .push((c.global_id.clone(), "no IfcWall with this GlobalId".into()));
            continue;
        };
        let t = Vector3::from(c.translation);
        if !t.iter().all(|x| x.is_finite()) {
            report
                .skipped
                .push((c.global_id.clone(), "non-finite translation".into()));
            continue;
        }
        let (wrec, wargs) = model.args(wall)?;
        let Some(Arg::Ref(lp)) = wargs.get(5) else {
            report
                .skipped
                .push((c.global_id.clone(), "wall has no ObjectPlacement".into()));
            continue;
        };
        let lp = *lp;
        let (lrec, largs) = model.args(lp)?;
        if lrec.name != "IFCLOCALPLACEMENT" || replaced.contains_key(&lp) {
            report.skipped.push((
                c.global_id.clone(),
                format!("placement #{lp} is {} or already moved", lrec.name),
            ));
            continue;
        }
        let parent_rot = match largs.first() {
            Some(Arg::Ref(p)) => model.world_rotation(*p, 0)?,
            _ => Matrix3::identity(),
        };
        let Some(Arg::Ref(axis)) = largs.get(1) else {
            report.skipped.push((
                c.global_id.clone(),
                "placement has no relative placement".into(),
            ));
            continue;
        };
        let (arec, _) = model.args(*axis)?;
        if arec.name != "IFCAXIS2PLACEMENT3D" {
            report.skipped.push((
                c.global_id.clone(),
                format!("relative placement is {}", arec.name),
            ));
            continue;
        }
        let araw = raw_args(&arec.args_text);
        let Some(loc_id) = araw
            .first()
            .and_then(|s| s.strip_prefix('#'))
            .and_then(|s| s.parse::<u64>().ok())
        else {
            report.skipped.push((
                c.global_id.clone(),
                "axis placement without location".into(),
            ));
            continue;
        };
        let loc = model.vec3(loc_id, [0.0; 3])?;
        let delta = parent_rot.transpose() * (t / unit);
        let new_loc = loc + delta;
        let pt = next_id;
        let ax = next_id + 1;
        next_id += 2;
        appended.push_str(&format!(
            "#{pt}=IFCCARTESIANPOINT(({},{},{}));\n#{ax}=IFCAXIS2PLACEMENT3D(#{pt},{},{});\n",
            fmt_real(new_loc.x),
            fmt_real(new_loc.y),
            fmt_real(new_loc.z),
            araw.get(1).map(String::as_str).unwrap_or("$"),
            araw.get(2).map(String::as_str).unwrap_or("$"),
        ));
        let lraw = raw_args(&lrec.args_text);
        let rel = lraw.first().cloned().unwrap_or_else(|| "$".into());
        if placement_users.get(&lp).copied().unwrap_or(0) <= 1 {
            replaced.insert(lp, format!("#{lp}=IFCLOCALPLACEMENT({rel},#{ax});"));
        } else {
            // Shared placement: give the wall its own, leave the others where they are.
            let np = next_id;
            next_id += 1;
            appended.push_str(&format!("#{np}=IFCLOCALPLACEMENT({rel},#{ax});\n"));
            let mut wraw = raw_args(&wrec.args_text);
            wraw[5] = format!("#{np}");
            let name = &text[wrec.start..wrec.end];
            let head = name.split('(').next().unwrap_or("").trim();
            replaced.insert(wall, format!("{head}({});", wraw.join(",")));
        }
        report.corrected.push(c.global_id.clone());
    }
    // Rebuild: untouched bytes verbatim, replaced records swapped, new records at the end.
    let mut spans: Vec<(usize, usize, &String)> = replaced
        .iter()
        .map(|(id, s)| (recs[id].start, recs[id].end, s))
        .collect();
    spans.sort_by_key(|s| s.0);
    let mut out = String::with_capacity(text.len() + appended.len() + 256);
    let mut cursor = 0;
    for (s, e, new) in spans {
        out.push_str(&text[cursor..s]);
        out.push_str(new);
        cursor = e;
    }
    out.push_str(&text[cursor..endsec]);
    out.push_str(&appended);
    out.push_str(&text[endsec..]);
    Ok((out, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n\
#1=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);\n#2=IFCUNITASSIGNMENT((#1));\n\
#3=IFCCARTESIANPOINT((0.,0.,0.));\n#4=IFCDIRECTION((0.,0.,1.));\n#5=IFCDIRECTION((0.,1.,0.));\n\
#6=IFCAXIS2PLACEMENT3D(#3,#4,#5);\n#7=IFCLOCALPLACEMENT($,#6);\n\
#8=IFCCARTESIANPOINT((1000.,0.,0.));\n#9=IFCAXIS2PLACEMENT3D(#8,$,$);\n#10=IFCLOCALPLACEMENT(#7,#9);\n\
#11=IFCWALL('2O2Fr$t4X7Zf8NOew3FLOH',$,'W; ''a''',$,$,#10,$,$,.STANDARD.);\nENDSEC;\nEND-ISO-10303-21;\n";

    #[test]
    fn shifts_in_the_parent_frame_and_file_unit_keeping_other_bytes() {
        let c = WallCorrection {
            global_id: "2O2Fr$t4X7Zf8NOew3FLOH".into(),
            translation: [0.0, 0.02, 0.0],
        };
        let (out, rep) = correct_walls(MINI, &[c]).unwrap();
        assert_eq!(rep.corrected.len(), 1);
        // Parent frame is rotated 90 deg about z (x axis = world y): world +y 20 mm = local +x 20.
        assert!(
            out.contains("#12=IFCCARTESIANPOINT((1020.0,0.0,0.0));"),
            "{out}"
        );
        assert!(out.contains("#10=IFCLOCALPLACEMENT(#7,#13);"));
        for line in MINI.lines().filter(|l| {
            !l.starts_with("#10=") && !l.starts_with("ENDSEC") && !l.starts_with("END-")
        }) {
            assert!(out.contains(line), "lost {line}");
        }
        let (recs, _) = records(&out).unwrap();
        assert_eq!(recs.len(), 13);
    }

    #[test]
    fn unknown_walls_are_reported_and_broken_text_is_an_error() {
        let c = WallCorrection {
            global_id: "nope".into(),
            translation: [0.0; 3],
        };
        let (out, rep) = correct_walls(MINI, &[c]).unwrap();
        assert_eq!(out, MINI);
        assert_eq!(rep.skipped.len(), 1);
        assert!(matches!(
            correct_walls("HEADER;", &[]),
            Err(AsBuiltError::NoDataSection)
        ));
        let truncated = &MINI[..MINI.find("#11=").unwrap() + 20];
        assert!(correct_walls(truncated, &[]).is_err());
    }
}
