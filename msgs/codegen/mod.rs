//! The bimscan-msgs code generator: `.msg`/`.srv`/`.action` text in, Rust source out.
//!
//! Used by `build.rs`. Kept dependency-free so the build script stays cheap.

pub mod parse;

use parse::{Base, IdlFile, MsgSpec, Shape};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

/// Finds every interface file: `idl_root/<pkg>/{msg,srv,action}/*` and
/// `own_root/bimscan_msgs/{msg,srv,action}/*`, sorted by path.
pub fn collect_files(idl_root: &Path, own_root: &Path) -> Result<Vec<IdlFile>, String> {
    let mut pkg_dirs = Vec::new();
    let entries =
        std::fs::read_dir(idl_root).map_err(|e| format!("{}: {e}", idl_root.display()))?;
    for e in entries {
        let e = e.map_err(|e| e.to_string())?;
        if e.path().is_dir() {
            pkg_dirs.push(e.path());
        }
    }
    pkg_dirs.push(own_root.join("bimscan_msgs"));
    pkg_dirs.sort();
    let mut files = Vec::new();
    for dir in pkg_dirs {
        let pkg = dir
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| format!("bad package dir {}", dir.display()))?
            .to_string();
        for ns in ["msg", "srv", "action"] {
            let sub = dir.join(ns);
            let Ok(rd) = std::fs::read_dir(&sub) else {
                continue;
            };
            let mut paths: Vec<_> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            paths.sort();
            for path in paths {
                if path.extension().and_then(|x| x.to_str()) != Some(ns) {
                    continue;
                }
                let name = path
                    .file_stem()
                    .and_then(|n| n.to_str())
                    .ok_or_else(|| format!("bad file name {}", path.display()))?
                    .to_string();
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                files.push(IdlFile {
                    path,
                    pkg: pkg.clone(),
                    ns: ns.to_string(),
                    name,
                    text,
                });
            }
        }
    }
    Ok(files)
}

/// One generated struct.
struct TypeDef {
    pkg: String,
    ns: String,
    /// ROS name inside the namespace, e.g. `GetMap_Request`.
    name: String,
    /// The definition text that bags embed for this type.
    text: String,
    spec: MsgSpec,
    source: String,
}

impl TypeDef {
    fn key(&self) -> String {
        format!("{}/{}/{}", self.pkg, self.ns, self.name)
    }
    fn rust(&self) -> String {
        self.name.replace('_', "")
    }
}

/// A service or action (the marker type that ties its parts together).
struct Compound {
    pkg: String,
    ns: String,
    name: String,
}

const ACTION_WRAPPERS: &[(&str, &str)] = &[
    (
        "SendGoal_Request",
        "unique_identifier_msgs/UUID goal_id\n{N}_Goal goal\n",
    ),
    (
        "SendGoal_Response",
        "bool accepted\nbuiltin_interfaces/Time stamp\n",
    ),
    ("GetResult_Request", "unique_identifier_msgs/UUID goal_id\n"),
    ("GetResult_Response", "int8 status\n{N}_Result result\n"),
    (
        "FeedbackMessage",
        "unique_identifier_msgs/UUID goal_id\n{N}_Feedback feedback\n",
    ),
];

/// Generates the Rust source for all files.
pub fn generate(files: &[IdlFile]) -> Result<String, String> {
    let mut defs: BTreeMap<String, TypeDef> = BTreeMap::new();
    let mut compounds = Vec::new();
    for f in files {
        let what = f.path.display().to_string();
        let mut add = |name: String, text: String| -> Result<(), String> {
            let spec = parse::parse_msg(&text, &what)?;
            let def = TypeDef {
                pkg: f.pkg.clone(),
                ns: f.ns.clone(),
                name,
                text,
                spec,
                source: what.clone(),
            };
            if defs.insert(def.key(), def).is_some() {
                return Err(format!("{what}: duplicate type"));
            }
            Ok(())
        };
        match f.ns.as_str() {
            "msg" => add(f.name.clone(), f.text.clone())?,
            "srv" => {
                let s = parse::split_sections(&f.text);
                if s.len() != 2 {
                    return Err(format!("{what}: a .srv needs exactly one `---` line"));
                }
                add(format!("{}_Request", f.name), s[0].clone())?;
                add(format!("{}_Response", f.name), s[1].clone())?;
                compounds.push(Compound {
                    pkg: f.pkg.clone(),
                    ns: f.ns.clone(),
                    name: f.name.clone(),
                });
            }
            _ => {
                let s = parse::split_sections(&f.text);
                if s.len() != 3 {
                    return Err(format!("{what}: an .action needs exactly two `---` lines"));
                }
                for (part, text) in ["Goal", "Result", "Feedback"].iter().zip(s) {
                    add(format!("{}_{part}", f.name), text)?;
                }
                for (suffix, text) in ACTION_WRAPPERS {
                    add(format!("{}_{suffix}", f.name), text.replace("{N}", &f.name))?;
                }
                compounds.push(Compound {
                    pkg: f.pkg.clone(),
                    ns: f.ns.clone(),
                    name: f.name.clone(),
                });
            }
        }
    }
    let resolver = Resolver { defs: &defs };
    // Rust names must be unique per package module.
    let mut rust_names = BTreeSet::new();
    for d in defs.values() {
        if !rust_names.insert((d.pkg.clone(), d.rust())) {
            return Err(format!(
                "{}: Rust name {}::{} is taken twice",
                d.source,
                d.pkg,
                d.rust()
            ));
        }
    }

    let mut out = String::new();
    out.push_str(
        "// @generated by msgs/build.rs from the .msg/.srv/.action files. Do not edit.\n\n",
    );
    let packages: BTreeSet<&str> = defs.values().map(|d| d.pkg.as_str()).collect();
    let mut infos = String::new();
    for pkg in &packages {
        writeln!(out, "/// ROS 2 package `{pkg}`.").ok();
        writeln!(out, "pub mod {pkg} {{").ok();
        for d in defs.values().filter(|d| d.pkg == *pkg) {
            emit_struct(&mut out, d, &resolver)?;
            emit_info(&mut infos, d, &resolver)?;
        }
        for (ns, trait_name) in [("srv", "RosService"), ("action", "RosAction")] {
            let items: Vec<&Compound> = compounds
                .iter()
                .filter(|c| c.pkg == *pkg && c.ns == ns)
                .collect();
            if items.is_empty() {
                continue;
            }
            writeln!(out, "/// Marker types of the {ns} interfaces of `{pkg}`.").ok();
            writeln!(out, "pub mod {ns} {{").ok();
            for c in items {
                emit_compound(&mut out, c, trait_name);
            }
            out.push_str("}\n");
        }
        out.push_str("}\n\n");
    }
    out.push_str("/// Every generated type, sorted by ROS type name.\n");
    out.push_str("pub static ALL_TYPES: &[crate::TypeInfo] = &[\n");
    out.push_str(&infos);
    out.push_str("];\n\n");
    emit_dispatch(&mut out, &defs);
    Ok(out)
}

struct Resolver<'a> {
    defs: &'a BTreeMap<String, TypeDef>,
}

impl Resolver<'_> {
    /// Finds the type a name refers to, as written in a file of `ctx_pkg`.
    fn resolve(&self, written: &str, ctx_pkg: &str) -> Option<&TypeDef> {
        let parts: Vec<&str> = written.split('/').collect();
        let candidates = match parts.as_slice() {
            [n] => vec![
                format!("{ctx_pkg}/msg/{n}"),
                format!("{ctx_pkg}/action/{n}"),
            ],
            [p, n] => vec![format!("{p}/msg/{n}"), format!("{p}/action/{n}")],
            [p, ns, n] => vec![format!("{p}/{ns}/{n}")],
            _ => vec![],
        };
        candidates.iter().find_map(|k| self.defs.get(k))
    }

    fn resolve_or_err(&self, written: &str, d: &TypeDef) -> Result<&TypeDef, String> {
        self.resolve(written, &d.pkg).ok_or_else(|| {
            format!(
                "{}: unknown type `{written}` (add its .msg under msgs/idl/)",
                d.source
            )
        })
    }

    /// The `ros2msg` schema text, built exactly as rosbag2's `get_full_text` does.
    fn schema_text(&self, root: &TypeDef) -> Result<String, String> {
        let mut seen = BTreeSet::new();
        self.append_recursive(root, &mut seen, 0)
    }

    fn append_recursive(
        &self,
        d: &TypeDef,
        seen: &mut BTreeSet<String>,
        depth: usize,
    ) -> Result<String, String> {
        if depth > 50 {
            return Err(format!("{}: recursive type definition", d.source));
        }
        let mut result = d.text.clone();
        for dep in parse::rosbag2_dependencies(&d.text, &d.pkg) {
            if seen.insert(dep.clone()) {
                let dd = self.resolve_or_err(&dep, d)?;
                result.push('\n');
                result.push_str(&"=".repeat(80));
                result.push_str("\nMSG: ");
                result.push_str(&dep);
                result.push('\n');
                result.push_str(&self.append_recursive(dd, seen, depth + 1)?);
            }
        }
        Ok(result)
    }
}

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "else", "enum", "extern", "false", "fn", "for", "if",
    "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "static",
    "struct", "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn",
    "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized",
    "virtual", "yield", "try", "gen",
];

fn rust_ident(name: &str, source: &str) -> Result<String, String> {
    if ["self", "super", "crate", "Self"].contains(&name) {
        return Err(format!(
            "{source}: field name `{name}` cannot be a Rust identifier"
        ));
    }
    Ok(if KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_string()
    })
}

fn prim_rust(p: &str) -> &'static str {
    match p {
        "bool" => "bool",
        "byte" | "char" | "uint8" => "u8",
        "int8" => "i8",
        "int16" => "i16",
        "uint16" => "u16",
        "int32" => "i32",
        "uint32" => "u32",
        "int64" => "i64",
        "uint64" => "u64",
        "float32" => "f32",
        "float64" => "f64",
        _ => "::std::string::String",
    }
}

fn elem_rust(f: &parse::Field, d: &TypeDef, r: &Resolver) -> Result<String, String> {
    Ok(match &f.base {
        Base::Prim(p) => prim_rust(p).to_string(),
        Base::Named(n) => {
            let t = r.resolve_or_err(n, d)?;
            format!("crate::{}::{}", t.pkg, t.rust())
        }
    })
}

fn is_byte(f: &parse::Field) -> bool {
    matches!(&f.base, Base::Prim(p) if prim_rust(p) == "u8")
}

fn doc_attr(out: &mut String, indent: &str, doc: &str) {
    for line in doc.lines() {
        writeln!(out, "{indent}#[doc = {:?}]", format!(" {line}")).ok();
    }
}

fn emit_struct(out: &mut String, d: &TypeDef, r: &Resolver) -> Result<(), String> {
    let rust = d.rust();
    let key = d.key();
    let mut doc = format!("`{key}`");
    if !d.spec.doc.trim().is_empty() {
        doc.push_str("\n\n");
        doc.push_str(&d.spec.doc);
    }
    doc_attr(out, "", &doc);
    out.push_str("#[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]\n");
    writeln!(out, "pub struct {rust} {{").ok();
    let mut defaults = Vec::new();
    if d.spec.fields.is_empty() {
        out.push_str("    /// Placeholder member: IDL structures need at least one member (a `uint8` on the wire).\n");
        out.push_str("    pub structure_needs_at_least_one_member: u8,\n");
        defaults.push((
            "structure_needs_at_least_one_member".to_string(),
            "0".to_string(),
        ));
    }
    for f in &d.spec.fields {
        let elem = elem_rust(f, d, r)?;
        let ident = rust_ident(&f.name, &d.source)?;
        let (ty, attr) = match f.shape {
            Shape::Scalar => (elem.clone(), None),
            Shape::Fixed(n) => (format!("[{elem}; {n}]"), Some("crate::cdr::fixed_array")),
            Shape::Unbounded | Shape::Bounded(_) if is_byte(f) => {
                (format!("::std::vec::Vec<{elem}>"), Some("::serde_bytes"))
            }
            Shape::Unbounded | Shape::Bounded(_) => (format!("::std::vec::Vec<{elem}>"), None),
        };
        let mut fdoc = format!("`{}`", f.type_text);
        if !f.doc.trim().is_empty() {
            fdoc.push_str(": ");
            fdoc.push_str(&f.doc);
        }
        doc_attr(out, "    ", &fdoc);
        if let Some(a) = attr {
            writeln!(out, "    #[serde(with = {a:?})]").ok();
        }
        writeln!(out, "    pub {ident}: {ty},").ok();
        let dv = match &f.default {
            Some(v) => default_literal(f, v, &elem)
                .map_err(|e| format!("{}: field {}: {e}", d.source, f.name))?,
            None if matches!(f.shape, Shape::Fixed(_)) => {
                "::core::array::from_fn(|_| ::core::default::Default::default())".to_string()
            }
            None => "::core::default::Default::default()".to_string(),
        };
        defaults.push((ident, dv));
    }
    out.push_str("}\n");
    writeln!(out, "impl ::core::default::Default for {rust} {{").ok();
    out.push_str("    fn default() -> Self {\n        Self {\n");
    for (n, v) in defaults {
        writeln!(out, "            {n}: {v},").ok();
    }
    out.push_str("        }\n    }\n}\n");
    if !d.spec.constants.is_empty() {
        writeln!(out, "#[allow(non_upper_case_globals)]\nimpl {rust} {{").ok();
        for c in &d.spec.constants {
            let (ty, v) = constant_literal(&c.prim, &c.value)
                .map_err(|e| format!("{}: constant {}: {e}", d.source, c.name))?;
            let doc = if c.doc.is_empty() {
                format!("`{} {}={}`", c.prim, c.name, c.value)
            } else {
                c.doc.clone()
            };
            doc_attr(out, "    ", &doc);
            writeln!(out, "    pub const {}: {ty} = {v};", c.name).ok();
        }
        out.push_str("}\n");
    }
    let schema = r.schema_text(d)?;
    let dds = format!("{}::{}::dds_::{}_", d.pkg, d.ns, d.name);
    writeln!(out, "impl crate::RosMessage for {rust} {{").ok();
    writeln!(out, "    const TYPE_NAME: &'static str = {key:?};").ok();
    writeln!(out, "    const DDS_TYPE_NAME: &'static str = {dds:?};").ok();
    writeln!(
        out,
        "    fn schema_text() -> &'static str {{\n        {schema:?}\n    }}"
    )
    .ok();
    out.push_str("}\n");
    out.push_str("#[cfg(feature = \"ros2-client\")]\n");
    writeln!(out, "impl ::ros2_client::Message for {rust} {{}}\n").ok();
    Ok(())
}

fn emit_compound(out: &mut String, c: &Compound, trait_name: &str) {
    let n = &c.name;
    writeln!(out, "/// `{}/{}/{n}`.", c.pkg, c.ns).ok();
    writeln!(
        out,
        "#[derive(Debug, Clone, Copy, Default)]\npub struct {n};"
    )
    .ok();
    writeln!(out, "impl crate::{trait_name} for {n} {{").ok();
    writeln!(
        out,
        "    const TYPE_NAME: &'static str = \"{}/{}/{n}\";",
        c.pkg, c.ns
    )
    .ok();
    let parts: &[&str] = if c.ns == "srv" {
        &["Request", "Response"]
    } else {
        &[
            "Goal",
            "Result",
            "Feedback",
            "SendGoalRequest",
            "SendGoalResponse",
            "GetResultRequest",
            "GetResultResponse",
            "FeedbackMessage",
        ]
    };
    for p in parts {
        writeln!(out, "    type {p} = super::{n}{p};").ok();
    }
    out.push_str("}\n");
}

fn emit_info(out: &mut String, d: &TypeDef, r: &Resolver) -> Result<(), String> {
    writeln!(out, "    crate::TypeInfo {{").ok();
    writeln!(out, "        type_name: {:?},", d.key()).ok();
    writeln!(
        out,
        "        dds_type_name: <crate::{}::{} as crate::RosMessage>::DDS_TYPE_NAME,",
        d.pkg,
        d.rust()
    )
    .ok();
    writeln!(
        out,
        "        schema_text: <crate::{}::{} as crate::RosMessage>::schema_text,",
        d.pkg,
        d.rust()
    )
    .ok();
    out.push_str("        fields: &[\n");
    if d.spec.fields.is_empty() {
        out.push_str("            crate::FieldInfo { name: \"structure_needs_at_least_one_member\", base: \"uint8\", string_bound: None, shape: crate::Shape::Scalar },\n");
    }
    for f in &d.spec.fields {
        let (base, bound) = match &f.base {
            Base::Prim(p) => {
                let bound = f
                    .type_text
                    .split('[')
                    .next()
                    .and_then(|t| t.split_once("<="))
                    .map(|(_, b)| b.to_string());
                (p.clone(), bound)
            }
            Base::Named(n) => (r.resolve_or_err(n, d)?.key(), None),
        };
        let shape = match f.shape {
            Shape::Scalar => "Scalar".to_string(),
            Shape::Fixed(n) => format!("Fixed({n})"),
            Shape::Unbounded => "Unbounded".to_string(),
            Shape::Bounded(n) => format!("Bounded({n})"),
        };
        let bound = bound.map_or("None".to_string(), |b| format!("Some({b})"));
        writeln!(
            out,
            "            crate::FieldInfo {{ name: {:?}, base: {base:?}, string_bound: {bound}, shape: crate::Shape::{shape} }},",
            f.name
        )
        .ok();
    }
    out.push_str("        ],\n    },\n");
    Ok(())
}

fn emit_dispatch(out: &mut String, defs: &BTreeMap<String, TypeDef>) {
    out.push_str("/// Calls `f` with the Rust type registered for a ROS type name.\n");
    out.push_str("pub(crate) fn with_type<V: crate::TypeVisitor>(type_name: &str, v: V) -> Option<V::Output> {\n");
    out.push_str("    let type_name = crate::normalize_type_name(type_name);\n");
    out.push_str("    Some(match type_name.as_ref() {\n");
    for d in defs.values() {
        writeln!(
            out,
            "        {:?} => v.visit::<crate::{}::{}>(),",
            d.key(),
            d.pkg,
            d.rust()
        )
        .ok();
    }
    out.push_str("        _ => return None,\n    })\n}\n");
}

fn default_literal(f: &parse::Field, v: &str, elem: &str) -> Result<String, String> {
    let prim = match &f.base {
        Base::Prim(p) => p.as_str(),
        Base::Named(_) => return Err("only primitive fields can have default values".into()),
    };
    match f.shape {
        Shape::Scalar => {
            let lit = constant_literal(prim, v)?.1;
            Ok(if prim == "string" {
                format!("::std::string::String::from({lit})")
            } else {
                lit
            })
        }
        _ => {
            let inner = v
                .trim()
                .strip_prefix('[')
                .and_then(|s| s.strip_suffix(']'))
                .ok_or_else(|| format!("array default `{v}` must be written [a, b, ...]"))?;
            let mut items = Vec::new();
            for item in inner.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                let lit = constant_literal(prim, item)?.1;
                items.push(if prim == "string" {
                    format!("::std::string::String::from({lit})")
                } else {
                    lit
                });
            }
            match f.shape {
                Shape::Fixed(n) if items.len() != n => {
                    Err(format!("default has {} items, the array {n}", items.len()))
                }
                Shape::Fixed(_) => Ok(format!("[{}]", items.join(", "))),
                Shape::Bounded(n) if items.len() > n => {
                    Err(format!("default has {} items, bound is {n}", items.len()))
                }
                _ => Ok(format!(
                    "::std::vec![{}] as ::std::vec::Vec<{elem}>",
                    items.join(", ")
                )),
            }
        }
    }
}

/// Rust type and literal for a constant (or a scalar default) of primitive type `prim`.
fn constant_literal(prim: &str, v: &str) -> Result<(String, String), String> {
    let v = v.trim();
    let ty = if prim == "string" {
        "&'static str".to_string()
    } else {
        prim_rust(prim).to_string()
    };
    let lit = match prim {
        "bool" => match v {
            "true" | "True" | "1" => "true".to_string(),
            "false" | "False" | "0" => "false".to_string(),
            _ => return Err(format!("bad bool value `{v}`")),
        },
        "float32" | "float64" => {
            let x: f64 = v.parse().map_err(|_| format!("bad float value `{v}`"))?;
            if !x.is_finite() {
                return Err(format!("non-finite value `{v}`"));
            }
            format!("{x:?}_{}", prim_rust(prim))
        }
        "string" => {
            let unq = if v.len() >= 2
                && ((v.starts_with('"') && v.ends_with('"'))
                    || (v.starts_with('\'') && v.ends_with('\'')))
            {
                &v[1..v.len() - 1]
            } else {
                v
            };
            format!("{unq:?}")
        }
        _ => {
            let x: i128 = v.parse().map_err(|_| format!("bad integer value `{v}`"))?;
            let (lo, hi): (i128, i128) = match prim_rust(prim) {
                "i8" => (i8::MIN.into(), i8::MAX.into()),
                "u8" => (0, u8::MAX.into()),
                "i16" => (i16::MIN.into(), i16::MAX.into()),
                "u16" => (0, u16::MAX.into()),
                "i32" => (i32::MIN.into(), i32::MAX.into()),
                "u32" => (0, u32::MAX.into()),
                "i64" => (i64::MIN.into(), i64::MAX.into()),
                _ => (0, u64::MAX.into()),
            };
            if x < lo || x > hi {
                return Err(format!("value {v} out of range for {prim}"));
            }
            format!("{x}_{}", prim_rust(prim))
        }
    };
    Ok((ty, lit))
}
