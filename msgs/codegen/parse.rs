//! Parser for the ROS 2 `.msg` text (also the sections of `.srv` and `.action` files).

use std::path::PathBuf;

/// One interface file found on disk.
#[derive(Debug, Clone)]
pub struct IdlFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// ROS package, e.g. `nav_msgs`.
    pub pkg: String,
    /// `msg`, `srv` or `action`.
    pub ns: String,
    /// Interface name, e.g. `OccupancyGrid`.
    pub name: String,
    /// File contents, verbatim.
    pub text: String,
}

/// Primitive ROS 2 field types.
pub const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

/// Element type of a field.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    /// A primitive (`string` and bounded strings included).
    Prim(String),
    /// Another message, by the name as written (`pkg/Name`, `Name`, `pkg/msg/Name`).
    Named(String),
}

/// Array shape of a field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Scalar,
    Fixed(usize),
    Unbounded,
    Bounded(usize),
}

/// A field line: `type name [default]`.
#[derive(Debug, Clone)]
pub struct Field {
    pub base: Base,
    pub shape: Shape,
    /// The type as written, e.g. `float64[36]`.
    pub type_text: String,
    pub name: String,
    pub default: Option<String>,
    pub doc: String,
}

/// A constant line: `type NAME=value`.
#[derive(Debug, Clone)]
pub struct Constant {
    pub prim: String,
    pub name: String,
    pub value: String,
    pub doc: String,
}

/// One message definition (a `.msg` file or one section of a `.srv`/`.action`).
#[derive(Debug, Clone, Default)]
pub struct MsgSpec {
    pub doc: String,
    pub fields: Vec<Field>,
    pub constants: Vec<Constant>,
}

/// Splits a `.srv` or `.action` text at its `---` separator lines.
pub fn split_sections(text: &str) -> Vec<String> {
    let mut sections = vec![String::new()];
    for line in text.lines() {
        if line.trim() == "---" {
            sections.push(String::new());
        } else {
            let cur = sections.last_mut().expect("sections is never empty");
            cur.push_str(line);
            cur.push('\n');
        }
    }
    sections
}

/// Parses message text; `what` names the source in errors.
pub fn parse_msg(text: &str, what: &str) -> Result<MsgSpec, String> {
    let mut spec = MsgSpec::default();
    let mut pending_doc: Vec<String> = Vec::new();
    let mut seen_member = false;
    for (lineno, raw) in text.lines().enumerate() {
        let err = |m: String| format!("{what}:{}: {m}: `{raw}`", lineno + 1);
        let line = raw.trim();
        if line.is_empty() {
            if !seen_member && spec.doc.is_empty() && !pending_doc.is_empty() {
                spec.doc = pending_doc.join("\n");
            }
            pending_doc.clear();
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            pending_doc.push(c.strip_prefix(' ').unwrap_or(c).to_string());
            continue;
        }
        let (ty, rest) = split_token(line);
        let rest = rest.trim_start();
        let (base, shape) = parse_type(ty).map_err(&err)?;
        // A constant is `NAME=value`; for strings the value is the rest of the line.
        let name_end = rest
            .find(|c: char| c.is_whitespace() || c == '=')
            .unwrap_or(rest.len());
        let name = &rest[..name_end];
        let after = rest[name_end..].trim_start();
        if name.is_empty() {
            return Err(err("missing field name".into()));
        }
        let doc_here = |after_value: &str, pending: &[String]| -> String {
            match after_value.find('#') {
                Some(i) => after_value[i + 1..].trim().to_string(),
                None => pending.join("\n"),
            }
        };
        if let Some(v) = after.strip_prefix('=') {
            let Base::Prim(prim) = base else {
                return Err(err("constants must have a primitive type".into()));
            };
            if shape != Shape::Scalar {
                return Err(err("array constants are not supported".into()));
            }
            let (value, doc) = if prim.starts_with("string") {
                (v.trim().to_string(), pending_doc.join("\n"))
            } else {
                let (val, _) = split_comment(v);
                (val.trim().to_string(), doc_here(v, &pending_doc))
            };
            if value.is_empty() {
                return Err(err("constant without a value".into()));
            }
            check_ident(name, true).map_err(&err)?;
            spec.constants.push(Constant {
                prim,
                name: name.to_string(),
                value,
                doc,
            });
        } else {
            check_ident(name, false).map_err(&err)?;
            let (def, _) = split_comment(after);
            let def = def.trim();
            let doc = doc_here(after, &pending_doc);
            spec.fields.push(Field {
                base,
                shape,
                type_text: ty.to_string(),
                name: name.to_string(),
                default: (!def.is_empty()).then(|| def.to_string()),
                doc,
            });
        }
        seen_member = true;
        pending_doc.clear();
    }
    Ok(spec)
}

/// Splits off a trailing `# comment`, ignoring `#` inside quotes.
fn split_comment(s: &str) -> (&str, &str) {
    let mut quote: Option<char> = None;
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') => return (&s[..i], &s[i..]),
            _ => {}
        }
    }
    (s, "")
}

fn split_token(line: &str) -> (&str, &str) {
    let end = line.find(char::is_whitespace).unwrap_or(line.len());
    (&line[..end], &line[end..])
}

/// Parses `type`, `type[]`, `type[N]`, `type[<=N]`, `string<=N`.
pub fn parse_type(t: &str) -> Result<(Base, Shape), String> {
    let (elem, shape) = match t.find('[') {
        Some(i) => {
            let inner = t[i + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("bad array type {t}"))?;
            let shape = if inner.is_empty() {
                Shape::Unbounded
            } else if let Some(n) = inner.strip_prefix("<=") {
                Shape::Bounded(n.parse().map_err(|_| format!("bad array bound in {t}"))?)
            } else {
                Shape::Fixed(
                    inner
                        .parse()
                        .map_err(|_| format!("bad array size in {t}"))?,
                )
            };
            (&t[..i], shape)
        }
        None => (t, Shape::Scalar),
    };
    let prim_name = elem.split("<=").next().unwrap_or(elem);
    if prim_name == "wstring" {
        return Err("wstring is not supported by bimscan's CDR codec".into());
    }
    if PRIMITIVES.contains(&prim_name) {
        if elem != prim_name {
            let bound = &elem[prim_name.len() + 2..];
            if prim_name != "string" || bound.parse::<usize>().is_err() {
                return Err(format!("bad bounded type {t}"));
            }
        }
        return Ok((Base::Prim(prim_name.to_string()), shape));
    }
    let ok = !elem.is_empty()
        && elem.split('/').count() <= 3
        && elem
            .split('/')
            .all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if !ok {
        return Err(format!("bad type name {t}"));
    }
    Ok((Base::Named(elem.to_string()), shape))
}

fn check_ident(name: &str, constant: bool) -> Result<(), String> {
    let first_ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic());
    let rest_ok = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    let case_ok = constant || !name.chars().any(|c| c.is_ascii_uppercase());
    if first_ok && rest_ok && case_ok {
        Ok(())
    } else {
        Err(format!(
            "bad {} name `{name}`",
            if constant { "constant" } else { "field" }
        ))
    }
}

/// Dependencies exactly as rosbag2's `parse_msg_dependencies` finds them: the first token of
/// every line (regex `(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+`), primitives skipped,
/// unqualified names prefixed with the package. Sorted (rosbag2 uses a `std::set`).
pub fn rosbag2_dependencies(text: &str, pkg: &str) -> std::collections::BTreeSet<String> {
    let mut deps = std::collections::BTreeSet::new();
    let bytes = text.as_bytes();
    let mut line_starts = vec![0usize];
    line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
    for &start in &line_starts {
        let mut i = start;
        while i < bytes.len() && (bytes[i] as char).is_ascii_whitespace() {
            i += 1;
        }
        let tok_start = i;
        while i < bytes.len()
            && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_' || bytes[i] == b'/')
        {
            i += 1;
        }
        if i == tok_start {
            continue;
        }
        let token = &text[tok_start..i];
        if i < bytes.len() && bytes[i] == b'[' {
            match text[i..].find(']') {
                Some(j) => i += j + 1,
                None => continue,
            }
        }
        if i >= bytes.len() || !(bytes[i] as char).is_ascii_whitespace() {
            continue;
        }
        if PRIMITIVES.contains(&token) {
            continue;
        }
        if token.contains('/') {
            deps.insert(token.to_string());
        } else {
            deps.insert(format!("{pkg}/{token}"));
        }
    }
    deps
}
