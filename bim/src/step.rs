//! A small IFC4 STEP (ISO 10303-21) writer.
//!
//! Two layers:
//! - [`StepWriter`]: entity instances with sequential ids, correctly escaped strings and reals;
//! - [`IfcModel`]: the IFC4 frame every file needs (owner history, units, representation
//!   contexts, IfcProject / IfcSite / IfcBuilding / IfcBuildingStorey) plus helpers for
//!   placements, shape representations, containment and property sets.
//!
//! Products (walls, spaces, pipe segments, ...) are built by the caller with [`StepWriter::add`]
//! on [`IfcModel::writer`] and then registered with [`IfcModel::contain_in_storey`].

use std::fmt::Write as _;

/// What went wrong while writing STEP.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StepError {
    /// A real attribute was NaN or infinite; STEP has no encoding for it.
    #[error("entity {entity}: non-finite real value {value} cannot be written to STEP")]
    NonFinite {
        /// The entity type being written.
        entity: String,
        /// The offending value.
        value: f64,
    },
    /// An entity name that is not a STEP keyword.
    #[error("invalid STEP entity name {0:?}")]
    BadEntityName(String),
    /// A direction of zero length.
    #[error("zero-length direction in {0}")]
    ZeroDirection(&'static str),
}

/// A reference to an entity instance (`#n`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u64);

/// One attribute value of an entity instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `#n`.
    Ref(Id),
    /// A string, escaped on output.
    Str(String),
    /// A real; always written with a decimal point.
    Real(f64),
    /// An integer.
    Int(i64),
    /// An enumeration literal, written `.NAME.`.
    Enum(&'static str),
    /// A boolean, written `.T.` / `.F.`.
    Bool(bool),
    /// An unset optional attribute, `$`.
    Null,
    /// A derived attribute, `*`.
    Derived,
    /// An aggregate `( ... )`.
    List(Vec<Value>),
    /// A typed value for SELECT attributes, e.g. `IFCLABEL('x')`.
    Typed(&'static str, Box<Value>),
}

impl Value {
    /// A string value.
    pub fn str(s: impl Into<String>) -> Self {
        Value::Str(s.into())
    }
    /// A list of references.
    pub fn refs(ids: &[Id]) -> Self {
        Value::List(ids.iter().map(|i| Value::Ref(*i)).collect())
    }
    /// A list of reals.
    pub fn reals(v: &[f64]) -> Self {
        Value::List(v.iter().map(|x| Value::Real(*x)).collect())
    }
    /// An optional string: `$` when `None`.
    pub fn opt_str(s: Option<&str>) -> Self {
        s.map_or(Value::Null, Value::str)
    }
}

impl From<Id> for Value {
    fn from(id: Id) -> Self {
        Value::Ref(id)
    }
}

/// Escapes a string for a STEP physical file (ISO 10303-21:2002 §6.4.3): `'` -> `''`,
/// `\` -> `\\`, characters outside printable ASCII as `\X2\hhhh\X0\` (UTF-16) so that any
/// Unicode text survives a round trip.
pub fn escape_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    let mut wide: Vec<u16> = Vec::new();
    let flush = |wide: &mut Vec<u16>, out: &mut String| {
        if !wide.is_empty() {
            out.push_str("\\X2\\");
            for u in wide.iter() {
                let _ = write!(out, "{u:04X}");
            }
            out.push_str("\\X0\\");
            wide.clear();
        }
    };
    for c in s.chars() {
        if (' '..='~').contains(&c) {
            flush(&mut wide, &mut out);
            match c {
                '\'' => out.push_str("''"),
                '\\' => out.push_str("\\\\"),
                _ => out.push(c),
            }
        } else {
            let mut buf = [0u16; 2];
            wide.extend_from_slice(c.encode_utf16(&mut buf));
        }
    }
    flush(&mut wide, &mut out);
    out
}

/// Formats a finite real the STEP way: always a decimal point, exponent as `E`.
pub fn format_real(x: f64) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    let x = if x == 0.0 { 0.0 } else { x }; // no "-0."
    let s = format!("{x:?}");
    let (mant, exp) = match s.find(['e', 'E']) {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s.as_str(), None),
    };
    let mut m = mant.to_string();
    if !m.contains('.') {
        m.push('.');
    }
    Some(match exp {
        Some(e) => format!("{m}E{e}"),
        None => m,
    })
}

fn write_value(out: &mut String, v: &Value, entity: &str) -> Result<(), StepError> {
    match v {
        Value::Ref(id) => {
            let _ = write!(out, "#{}", id.0);
        }
        Value::Str(s) => {
            out.push('\'');
            out.push_str(&escape_string(s));
            out.push('\'');
        }
        Value::Real(x) => out.push_str(&format_real(*x).ok_or_else(|| StepError::NonFinite {
            entity: entity.to_string(),
            value: *x,
        })?),
        Value::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Value::Enum(e) => {
            let _ = write!(out, ".{e}.");
        }
        Value::Bool(b) => out.push_str(if *b { ".T." } else { ".F." }),
        Value::Null => out.push('$'),
        Value::Derived => out.push('*'),
        Value::List(items) => {
            out.push('(');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_value(out, item, entity)?;
            }
            out.push(')');
        }
        Value::Typed(name, inner) => {
            out.push_str(name);
            out.push('(');
            write_value(out, inner, entity)?;
            out.push(')');
        }
    }
    Ok(())
}

/// The header section of a STEP file.
#[derive(Debug, Clone)]
pub struct StepHeader {
    /// FILE_DESCRIPTION description, e.g. `ViewDefinition [ReferenceView_V1.2]`.
    pub description: String,
    /// FILE_NAME name.
    pub file_name: String,
    /// FILE_NAME time stamp, ISO 8601.
    pub time_stamp: String,
    /// FILE_NAME author.
    pub author: String,
    /// FILE_NAME organization.
    pub organization: String,
    /// FILE_NAME preprocessor version / originating system.
    pub originating_system: String,
}

impl Default for StepHeader {
    fn default() -> Self {
        Self {
            description: "ViewDefinition [ReferenceView_V1.2]".into(),
            file_name: "bimscan.ifc".into(),
            time_stamp: "1970-01-01T00:00:00".into(),
            author: String::new(),
            organization: String::new(),
            originating_system: format!("bimscan {}", env!("CARGO_PKG_VERSION")),
        }
    }
}

/// Entity instances with sequential ids, serialised as an ISO 10303-21 file.
#[derive(Debug, Default, Clone)]
pub struct StepWriter {
    data: String,
    next: u64,
}

impl StepWriter {
    /// An empty writer; the first entity gets `#1`.
    pub fn new() -> Self {
        Self {
            data: String::new(),
            next: 1,
        }
    }

    /// Appends `#n=ENTITY(args);` and returns `#n`. The entity name is upper-cased.
    pub fn add(&mut self, entity: &str, args: &[Value]) -> Result<Id, StepError> {
        if entity.is_empty()
            || !entity
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(StepError::BadEntityName(entity.to_string()));
        }
        let upper = entity.to_ascii_uppercase();
        let mut line = String::with_capacity(32 + 16 * args.len());
        let id = Id(self.next);
        let _ = write!(line, "#{}={}(", id.0, upper);
        for (i, a) in args.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            write_value(&mut line, a, &upper)?;
        }
        line.push_str(");\n");
        self.data.push_str(&line);
        self.next += 1;
        Ok(id)
    }

    /// Number of entity instances written so far.
    pub fn len(&self) -> usize {
        (self.next - 1) as usize
    }

    /// True when no entity was written.
    pub fn is_empty(&self) -> bool {
        self.next == 1
    }

    /// The complete file text with an IFC4 header.
    pub fn finish(&self, header: &StepHeader) -> String {
        let s = |x: &str| format!("'{}'", escape_string(x));
        let mut out = String::with_capacity(self.data.len() + 512);
        out.push_str("ISO-10303-21;\nHEADER;\n");
        let _ = writeln!(out, "FILE_DESCRIPTION(({}),'2;1');", s(&header.description));
        let _ = writeln!(
            out,
            "FILE_NAME({},{},({}),({}),{},{},'');",
            s(&header.file_name),
            s(&header.time_stamp),
            s(&header.author),
            s(&header.organization),
            s(&header.originating_system),
            s(&header.originating_system)
        );
        out.push_str("FILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n");
        out.push_str(&self.data);
        out.push_str("ENDSEC;\nEND-ISO-10303-21;\n");
        out
    }
}

/// A 22-character IfcGloballyUniqueId derived deterministically from `seed`, so the same
/// input gives the same file (diffable output) while distinct seeds give distinct ids.
pub fn ifc_guid(seed: &str) -> String {
    const ALPHABET: &[u8; 64] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";
    // Two independent FNV-1a 64-bit hashes make 128 bits.
    let fnv = |basis: u64| {
        let mut h = basis;
        for b in seed.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    };
    let v: u128 =
        (u128::from(fnv(0xcbf2_9ce4_8422_2325)) << 64) | u128::from(fnv(0x6c62_272e_07bb_0142));
    let mut out = String::with_capacity(22);
    out.push(ALPHABET[(v >> 126) as usize] as char);
    for i in (0..21).rev() {
        out.push(ALPHABET[((v >> (6 * i)) & 63) as usize] as char);
    }
    out
}

/// Project-level information for the IFC frame.
#[derive(Debug, Clone)]
pub struct ProjectInfo {
    /// IfcProject name.
    pub name: String,
    /// IfcProject description.
    pub description: String,
    /// IfcSite name.
    pub site: String,
    /// IfcBuilding name.
    pub building: String,
    /// IfcBuildingStorey name.
    pub storey: String,
    /// Storey elevation in metres.
    pub storey_elevation: f64,
    /// Author for the owner history and the header.
    pub author: String,
    /// Organisation for the owner history and the header.
    pub organization: String,
    /// Creation time, seconds since the Unix epoch (IfcTimeStamp).
    pub creation_time: i64,
}

impl Default for ProjectInfo {
    fn default() -> Self {
        Self {
            name: "bimscan project".into(),
            description: String::new(),
            site: "Site".into(),
            building: "Building".into(),
            storey: "Storey 0".into(),
            storey_elevation: 0.0,
            author: "bimscan".into(),
            organization: "bimscan".into(),
            creation_time: 0,
        }
    }
}

/// A property value for [`IfcModel::add_property_set`].
#[derive(Debug, Clone, PartialEq)]
pub enum PropertyValue {
    /// IfcLabel.
    Label(String),
    /// IfcText.
    Text(String),
    /// IfcReal.
    Real(f64),
    /// IfcLengthMeasure (metres).
    Length(f64),
    /// IfcPlaneAngleMeasure (radians, the model's unit).
    Angle(f64),
    /// IfcInteger.
    Integer(i64),
    /// IfcBoolean.
    Boolean(bool),
}

impl PropertyValue {
    fn to_value(&self) -> Value {
        match self {
            PropertyValue::Label(s) => Value::Typed("IFCLABEL", Box::new(Value::str(s.clone()))),
            PropertyValue::Text(s) => Value::Typed("IFCTEXT", Box::new(Value::str(s.clone()))),
            PropertyValue::Real(x) => Value::Typed("IFCREAL", Box::new(Value::Real(*x))),
            PropertyValue::Length(x) => Value::Typed("IFCLENGTHMEASURE", Box::new(Value::Real(*x))),
            PropertyValue::Angle(x) => {
                Value::Typed("IFCPLANEANGLEMEASURE", Box::new(Value::Real(*x)))
            }
            PropertyValue::Integer(i) => Value::Typed("IFCINTEGER", Box::new(Value::Int(*i))),
            PropertyValue::Boolean(b) => Value::Typed("IFCBOOLEAN", Box::new(Value::Bool(*b))),
        }
    }
}

/// An IFC4 model under construction: the spatial frame is written by [`IfcModel::new`].
#[derive(Debug)]
pub struct IfcModel {
    w: StepWriter,
    info: ProjectInfo,
    /// IfcOwnerHistory every rooted entity refers to.
    pub owner_history: Id,
    /// The 3D 'Model' IfcGeometricRepresentationContext.
    pub model_context: Id,
    /// The 'Body' sub-context shape representations should use.
    pub body_context: Id,
    /// IfcProject.
    pub project: Id,
    /// IfcSite.
    pub site: Id,
    /// IfcBuilding.
    pub building: Id,
    /// IfcBuildingStorey.
    pub storey: Id,
    /// The storey's IfcLocalPlacement; products are placed relative to it.
    pub storey_placement: Id,
    contained: Vec<Id>,
    guid_counter: u64,
}

impl IfcModel {
    /// Writes owner history, units, contexts and the project/site/building/storey hierarchy.
    pub fn new(info: ProjectInfo) -> Result<Self, StepError> {
        let mut w = StepWriter::new();
        let person = w.add(
            "IFCPERSON",
            &[
                Value::Null,
                Value::str(info.author.clone()),
                Value::Null,
                Value::Null,
                Value::Null,
                Value::Null,
                Value::Null,
                Value::Null,
            ],
        )?;
        let org = w.add(
            "IFCORGANIZATION",
            &[
                Value::Null,
                Value::str(info.organization.clone()),
                Value::Null,
                Value::Null,
                Value::Null,
            ],
        )?;
        let person_org = w.add(
            "IFCPERSONANDORGANIZATION",
            &[person.into(), org.into(), Value::Null],
        )?;
        let app = w.add(
            "IFCAPPLICATION",
            &[
                org.into(),
                Value::str(env!("CARGO_PKG_VERSION")),
                Value::str("bimscan"),
                Value::str("bimscan"),
            ],
        )?;
        let owner_history = w.add(
            "IFCOWNERHISTORY",
            &[
                person_org.into(),
                app.into(),
                Value::Null,
                Value::Enum("ADDED"),
                Value::Null,
                Value::Null,
                Value::Null,
                Value::Int(info.creation_time),
            ],
        )?;
        let length = w.add(
            "IFCSIUNIT",
            &[
                Value::Derived,
                Value::Enum("LENGTHUNIT"),
                Value::Null,
                Value::Enum("METRE"),
            ],
        )?;
        let area = w.add(
            "IFCSIUNIT",
            &[
                Value::Derived,
                Value::Enum("AREAUNIT"),
                Value::Null,
                Value::Enum("SQUARE_METRE"),
            ],
        )?;
        let volume = w.add(
            "IFCSIUNIT",
            &[
                Value::Derived,
                Value::Enum("VOLUMEUNIT"),
                Value::Null,
                Value::Enum("CUBIC_METRE"),
            ],
        )?;
        let angle = w.add(
            "IFCSIUNIT",
            &[
                Value::Derived,
                Value::Enum("PLANEANGLEUNIT"),
                Value::Null,
                Value::Enum("RADIAN"),
            ],
        )?;
        let units = w.add(
            "IFCUNITASSIGNMENT",
            &[Value::refs(&[length, area, volume, angle])],
        )?;
        let origin = w.add("IFCCARTESIANPOINT", &[Value::reals(&[0.0, 0.0, 0.0])])?;
        let world = w.add(
            "IFCAXIS2PLACEMENT3D",
            &[origin.into(), Value::Null, Value::Null],
        )?;
        let model_context = w.add(
            "IFCGEOMETRICREPRESENTATIONCONTEXT",
            &[
                Value::Null,
                Value::str("Model"),
                Value::Int(3),
                Value::Real(1.0e-5),
                world.into(),
                Value::Null,
            ],
        )?;
        let body_context = w.add(
            "IFCGEOMETRICREPRESENTATIONSUBCONTEXT",
            &[
                Value::str("Body"),
                Value::str("Model"),
                Value::Derived,
                Value::Derived,
                Value::Derived,
                Value::Derived,
                model_context.into(),
                Value::Null,
                Value::Enum("MODEL_VIEW"),
                Value::Null,
            ],
        )?;
        let project = w.add(
            "IFCPROJECT",
            &[
                Value::str(ifc_guid(&format!("project/{}", info.name))),
                owner_history.into(),
                Value::str(info.name.clone()),
                Value::opt_str(
                    Some(&info.description)
                        .filter(|d| !d.is_empty())
                        .map(|s| s.as_str()),
                ),
                Value::Null,
                Value::Null,
                Value::Null,
                Value::refs(&[model_context]),
                units.into(),
            ],
        )?;
        let site_placement = w.add("IFCLOCALPLACEMENT", &[Value::Null, world.into()])?;
        let site = w.add(
            "IFCSITE",
            &[
                Value::str(ifc_guid(&format!("site/{}/{}", info.name, info.site))),
                owner_history.into(),
                Value::str(info.site.clone()),
                Value::Null,
                Value::Null,
                site_placement.into(),
                Value::Null,
                Value::Null,
                Value::Enum("ELEMENT"),
                Value::Null,
                Value::Null,
                Value::Null,
                Value::Null,
                Value::Null,
            ],
        )?;
        let building_axes = w.add(
            "IFCAXIS2PLACEMENT3D",
            &[origin.into(), Value::Null, Value::Null],
        )?;
        let building_placement = w.add(
            "IFCLOCALPLACEMENT",
            &[site_placement.into(), building_axes.into()],
        )?;
        let building = w.add(
            "IFCBUILDING",
            &[
                Value::str(ifc_guid(&format!(
                    "building/{}/{}",
                    info.name, info.building
                ))),
                owner_history.into(),
                Value::str(info.building.clone()),
                Value::Null,
                Value::Null,
                building_placement.into(),
                Value::Null,
                Value::Null,
                Value::Enum("ELEMENT"),
                Value::Null,
                Value::Null,
                Value::Null,
            ],
        )?;
        // The storey placement carries no elevation offset: product coordinates stay in the
        // cloud / model frame; the elevation is recorded as the storey attribute.
        let storey_axes = w.add(
            "IFCAXIS2PLACEMENT3D",
            &[origin.into(), Value::Null, Value::Null],
        )?;
        let storey_placement = w.add(
            "IFCLOCALPLACEMENT",
            &[building_placement.into(), storey_axes.into()],
        )?;
        let storey = w.add(
            "IFCBUILDINGSTOREY",
            &[
                Value::str(ifc_guid(&format!("storey/{}/{}", info.name, info.storey))),
                owner_history.into(),
                Value::str(info.storey.clone()),
                Value::Null,
                Value::Null,
                storey_placement.into(),
                Value::Null,
                Value::Null,
                Value::Enum("ELEMENT"),
                Value::Real(info.storey_elevation),
            ],
        )?;
        let mut model = Self {
            w,
            info,
            owner_history,
            model_context,
            body_context,
            project,
            site,
            building,
            storey,
            storey_placement,
            contained: Vec::new(),
            guid_counter: 0,
        };
        model.aggregate(project, &[site])?;
        model.aggregate(site, &[building])?;
        model.aggregate(building, &[storey])?;
        Ok(model)
    }

    /// The underlying writer, to add product entities.
    pub fn writer(&mut self) -> &mut StepWriter {
        &mut self.w
    }

    /// A fresh deterministic GlobalId for the next rooted entity, as a [`Value`].
    pub fn next_guid(&mut self, kind: &str) -> Value {
        self.guid_counter += 1;
        Value::str(ifc_guid(&format!(
            "{}/{}/{}",
            self.info.name, kind, self.guid_counter
        )))
    }

    /// IfcCartesianPoint (3D).
    pub fn point(&mut self, p: [f64; 3]) -> Result<Id, StepError> {
        self.w.add("IFCCARTESIANPOINT", &[Value::reals(&p)])
    }

    /// IfcCartesianPoint (2D).
    pub fn point2(&mut self, p: [f64; 2]) -> Result<Id, StepError> {
        self.w.add("IFCCARTESIANPOINT", &[Value::reals(&p)])
    }

    /// IfcDirection, normalised (3D).
    pub fn direction(&mut self, d: [f64; 3]) -> Result<Id, StepError> {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if !(n > 1e-12) {
            return Err(StepError::ZeroDirection("IfcDirection"));
        }
        self.w.add(
            "IFCDIRECTION",
            &[Value::reals(&[d[0] / n, d[1] / n, d[2] / n])],
        )
    }

    /// IfcAxis2Placement3D at `origin` with local Z `axis` and local X `ref_dir`
    /// (both `None` = global axes).
    pub fn axis2_placement(
        &mut self,
        origin: [f64; 3],
        axis: Option<[f64; 3]>,
        ref_dir: Option<[f64; 3]>,
    ) -> Result<Id, StepError> {
        let o = self.point(origin)?;
        let z = match axis {
            Some(a) => Value::Ref(self.direction(a)?),
            None => Value::Null,
        };
        let x = match ref_dir {
            Some(a) => Value::Ref(self.direction(a)?),
            None => Value::Null,
        };
        self.w.add("IFCAXIS2PLACEMENT3D", &[o.into(), z, x])
    }

    /// IfcLocalPlacement relative to placement `relative_to`, z up and local X `x_axis`.
    pub fn placement_in(
        &mut self,
        relative_to: Id,
        origin: [f64; 3],
        x_axis: [f64; 3],
    ) -> Result<Id, StepError> {
        let rel = self.axis2_placement(origin, Some([0.0, 0.0, 1.0]), Some(x_axis))?;
        self.w
            .add("IFCLOCALPLACEMENT", &[relative_to.into(), rel.into()])
    }

    /// IfcLocalPlacement relative to the storey.
    pub fn local_placement(
        &mut self,
        origin: [f64; 3],
        axis: Option<[f64; 3]>,
        ref_dir: Option<[f64; 3]>,
    ) -> Result<Id, StepError> {
        let rel = self.axis2_placement(origin, axis, ref_dir)?;
        self.w.add(
            "IFCLOCALPLACEMENT",
            &[self.storey_placement.into(), rel.into()],
        )
    }

    /// IfcProductDefinitionShape holding one 'Body' IfcShapeRepresentation of `items`
    /// (`rep_type` e.g. "SweptSolid", "Brep", "Tessellation").
    pub fn body_shape(&mut self, rep_type: &str, items: &[Id]) -> Result<Id, StepError> {
        let rep = self.w.add(
            "IFCSHAPEREPRESENTATION",
            &[
                self.body_context.into(),
                Value::str("Body"),
                Value::str(rep_type),
                Value::refs(items),
            ],
        )?;
        self.w.add(
            "IFCPRODUCTDEFINITIONSHAPE",
            &[Value::Null, Value::Null, Value::refs(&[rep])],
        )
    }

    /// Records `product` as contained in the storey (written by [`IfcModel::finish`]).
    pub fn contain_in_storey(&mut self, product: Id) {
        self.contained.push(product);
    }

    /// IfcRelAggregates `whole` -> `parts`.
    pub fn aggregate(&mut self, whole: Id, parts: &[Id]) -> Result<Id, StepError> {
        let guid = self.next_guid("aggregates");
        self.w.add(
            "IFCRELAGGREGATES",
            &[
                guid,
                self.owner_history.into(),
                Value::Null,
                Value::Null,
                whole.into(),
                Value::refs(parts),
            ],
        )
    }

    /// An IfcPropertySet of single values attached to `objects` by IfcRelDefinesByProperties.
    pub fn add_property_set(
        &mut self,
        objects: &[Id],
        name: &str,
        props: &[(String, PropertyValue)],
    ) -> Result<Id, StepError> {
        let mut ids = Vec::with_capacity(props.len());
        for (pname, v) in props {
            ids.push(self.w.add(
                "IFCPROPERTYSINGLEVALUE",
                &[
                    Value::str(pname.clone()),
                    Value::Null,
                    v.to_value(),
                    Value::Null,
                ],
            )?);
        }
        let guid = self.next_guid("pset");
        let pset = self.w.add(
            "IFCPROPERTYSET",
            &[
                guid,
                self.owner_history.into(),
                Value::str(name),
                Value::Null,
                Value::refs(&ids),
            ],
        )?;
        let guid = self.next_guid("defines");
        self.w.add(
            "IFCRELDEFINESBYPROPERTIES",
            &[
                guid,
                self.owner_history.into(),
                Value::Null,
                Value::Null,
                Value::refs(objects),
                pset.into(),
            ],
        )?;
        Ok(pset)
    }

    /// Writes the storey containment and returns the whole file text.
    pub fn finish(mut self, file_name: &str) -> Result<String, StepError> {
        if !self.contained.is_empty() {
            let guid = self.next_guid("contains");
            let contained = std::mem::take(&mut self.contained);
            self.w.add(
                "IFCRELCONTAINEDINSPATIALSTRUCTURE",
                &[
                    guid,
                    self.owner_history.into(),
                    Value::Null,
                    Value::Null,
                    Value::refs(&contained),
                    self.storey.into(),
                ],
            )?;
        }
        let header = StepHeader {
            file_name: file_name.to_string(),
            time_stamp: iso8601_utc(self.info.creation_time),
            author: self.info.author.clone(),
            organization: self.info.organization.clone(),
            ..StepHeader::default()
        };
        Ok(self.w.finish(&header))
    }
}

/// `YYYY-MM-DDThh:mm:ss` for seconds since the Unix epoch (proleptic Gregorian, UTC).
pub fn iso8601_utc(secs: i64) -> String {
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Civil-from-days (H. Hinnant's algorithm).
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
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}",
        rem / 3600,
        (rem % 3600) / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_are_escaped() {
        assert_eq!(escape_string("it's"), "it''s");
        assert_eq!(escape_string("a\\b"), "a\\\\b");
        assert_eq!(escape_string("Ø 50"), "\\X2\\00D8\\X0\\ 50");
        assert_eq!(escape_string("€😀"), "\\X2\\20ACD83DDE00\\X0\\");
    }

    #[test]
    fn reals_have_a_decimal_point() {
        assert_eq!(format_real(1.0).unwrap(), "1.0");
        assert_eq!(format_real(-0.0).unwrap(), "0.0");
        assert_eq!(format_real(1e-5).unwrap(), "1.E-5");
        assert_eq!(format_real(2.5e20).unwrap(), "2.5E20");
        assert!(format_real(f64::NAN).is_none());
    }

    #[test]
    fn non_finite_is_an_error_not_a_broken_file() {
        let mut w = StepWriter::new();
        let e = w
            .add("IFCCARTESIANPOINT", &[Value::reals(&[0.0, f64::INFINITY])])
            .unwrap_err();
        assert!(matches!(e, StepError::NonFinite { .. }));
        assert!(w.is_empty());
        assert!(w.add("IFC WALL", &[]).is_err());
    }

    #[test]
    fn guids_are_22_chars_distinct_and_stable() {
        let a = ifc_guid("a");
        assert_eq!(a.len(), 22);
        assert_eq!(a, ifc_guid("a"));
        assert_ne!(a, ifc_guid("b"));
        assert!("0123".contains(a.chars().next().unwrap()));
    }

    #[test]
    fn timestamps() {
        assert_eq!(iso8601_utc(0), "1970-01-01T00:00:00");
        assert_eq!(iso8601_utc(1_797_120_000), "2026-12-13T00:00:00");
    }

    #[test]
    fn model_has_the_spatial_hierarchy() {
        let mut m = IfcModel::new(ProjectInfo {
            name: "Test 'q'".into(),
            ..Default::default()
        })
        .unwrap();
        let pl = m
            .local_placement([1.0, 2.0, 3.0], Some([0.0, 0.0, 1.0]), None)
            .unwrap();
        let guid = m.next_guid("proxy");
        let oh = m.owner_history;
        let p = m
            .writer()
            .add(
                "IFCBUILDINGELEMENTPROXY",
                &[
                    guid,
                    oh.into(),
                    Value::str("x"),
                    Value::Null,
                    Value::Null,
                    pl.into(),
                    Value::Null,
                    Value::Null,
                    Value::Null,
                ],
            )
            .unwrap();
        m.contain_in_storey(p);
        m.add_property_set(
            &[p],
            "Pset_Test",
            &[("Width".into(), PropertyValue::Length(0.1))],
        )
        .unwrap();
        let text = m.finish("t.ifc").unwrap();
        assert!(text.starts_with("ISO-10303-21;\nHEADER;"));
        assert!(text.contains("FILE_SCHEMA(('IFC4'));"));
        assert!(text.contains("'Test ''q'''"));
        for e in [
            "IFCPROJECT(",
            "IFCSITE(",
            "IFCBUILDING(",
            "IFCBUILDINGSTOREY(",
            "IFCRELCONTAINEDINSPATIALSTRUCTURE(",
            "IFCLENGTHMEASURE(0.1)",
        ] {
            assert!(text.contains(e), "{e} missing");
        }
        assert_eq!(text.matches("IFCRELAGGREGATES(").count(), 3);
        assert!(text.ends_with("END-ISO-10303-21;\n"));
    }
}
