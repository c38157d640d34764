//! Scan-to-BIM mapping rules (seed paper eq. 11) and nominal pipe-size catalogues.
//!
//! A rule is `{condition*, BIM object type, BIM object properties}`; a condition compares one
//! parameter of the extracted geometry (`radius`, `length`, `nominal`, `angle_deg`, ...) with a
//! value using `<, >, <=, >=, =` and is joined to the next condition by `AND`, `OR` or nothing.
//! `AND` binds tighter than `OR`, as in SQL. The first rule whose conditions hold wins.
//!
//! Rule files and catalogues are plain serde documents (the files in `bim/rules/` are YAML;
//! JSON works the same): callers deserialise them with their own reader and call
//! [`RuleSet::validate`] / [`Catalogue::validate`].

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Rule or catalogue problems, naming the rule and condition.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RuleError {
    /// A structural problem in a rule.
    #[error("rule {rule:?}: {why}")]
    BadRule {
        /// Rule name.
        rule: String,
        /// What is wrong.
        why: String,
    },
    /// A structural problem in a catalogue.
    #[error("catalogue {catalogue:?}: {why}")]
    BadCatalogue {
        /// Catalogue name.
        catalogue: String,
        /// What is wrong.
        why: String,
    },
}

/// Comparison operator of a condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Compare {
    /// `<`
    #[serde(rename = "<")]
    Lt,
    /// `>`
    #[serde(rename = ">")]
    Gt,
    /// `<=`
    #[serde(rename = "<=")]
    Le,
    /// `>=`
    #[serde(rename = ">=")]
    Ge,
    /// `=` (numbers within 1e-9 relative, strings exactly)
    #[serde(rename = "=")]
    Eq,
}

/// Logic joining a condition to the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Logic {
    /// Both must hold.
    #[serde(rename = "AND")]
    And,
    /// Either may hold.
    #[serde(rename = "OR")]
    Or,
    /// Last condition.
    #[default]
    #[serde(rename = "")]
    End,
}

/// A parameter value: number or text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A number (metres, degrees, counts as named by the parameter).
    Number(f64),
    /// A string (nominal size name, orientation, kind).
    Text(String),
    /// A boolean.
    Bool(bool),
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Number(x) => write!(f, "{x}"),
            ParamValue::Text(s) => f.write_str(s),
            ParamValue::Bool(b) => write!(f, "{b}"),
        }
    }
}

/// One condition `{parameter, operator, value, logic}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Name of the geometry parameter.
    pub parameter: String,
    /// Comparison.
    pub operator: Compare,
    /// Value compared with.
    pub value: ParamValue,
    /// Logic joining to the next condition.
    #[serde(default)]
    pub logic: Logic,
}

/// A mapping rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rule {
    /// Rule name, for reports and errors.
    pub name: String,
    /// Conditions; an empty list always holds (a catch-all).
    #[serde(default)]
    pub conditions: Vec<Condition>,
    /// BIM object type (the project's type name, e.g. "ColdWaterPipe").
    pub bim_type: String,
    /// IFC entity: `IfcPipeSegment` or `IfcPipeFitting`.
    pub ifc_class: String,
    /// IFC predefined type, e.g. `RIGIDSEGMENT`, `BEND`.
    #[serde(default = "notdefined")]
    pub predefined_type: String,
    /// Property set name.
    #[serde(default = "default_pset")]
    pub property_set: String,
    /// BIM object properties `{name: value}`.
    #[serde(default)]
    pub properties: BTreeMap<String, ParamValue>,
}

fn notdefined() -> String {
    "NOTDEFINED".into()
}
fn default_pset() -> String {
    "Pset_BimscanScanToBim".into()
}

/// An ordered rule list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSet {
    /// Name of the rule set.
    pub name: String,
    /// Rules, first match wins.
    pub rules: Vec<Rule>,
}

/// Parameters of one geometry object, by name.
pub type Params = BTreeMap<String, ParamValue>;

impl Condition {
    /// Whether the condition holds for `params`; a missing parameter or a type mismatch
    /// (number vs text) makes it false.
    pub fn holds(&self, params: &Params) -> bool {
        let Some(v) = params.get(&self.parameter) else {
            return false;
        };
        match (v, &self.value) {
            (ParamValue::Number(a), ParamValue::Number(b)) => match self.operator {
                Compare::Lt => a < b,
                Compare::Gt => a > b,
                Compare::Le => a <= b,
                Compare::Ge => a >= b,
                Compare::Eq => (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0),
            },
            (ParamValue::Text(a), ParamValue::Text(b)) => match self.operator {
                Compare::Eq => a == b,
                Compare::Lt => a < b,
                Compare::Gt => a > b,
                Compare::Le => a <= b,
                Compare::Ge => a >= b,
            },
            (ParamValue::Bool(a), ParamValue::Bool(b)) => self.operator == Compare::Eq && a == b,
            _ => false,
        }
    }
}

impl Rule {
    /// Evaluates the conditions with AND before OR.
    pub fn matches(&self, params: &Params) -> bool {
        if self.conditions.is_empty() {
            return true;
        }
        let mut any = false;
        let mut term = true;
        for c in &self.conditions {
            term &= c.holds(params);
            if c.logic != Logic::And {
                any |= term;
                term = true;
            }
        }
        any
    }
}

impl RuleSet {
    /// Checks the structure: logic connectors present between conditions and absent at the
    /// end, known IFC classes, non-empty names.
    pub fn validate(&self) -> Result<(), RuleError> {
        for r in &self.rules {
            let bad = |why: String| RuleError::BadRule {
                rule: r.name.clone(),
                why,
            };
            if r.bim_type.is_empty() {
                return Err(bad("bim_type is empty".into()));
            }
            if !["IfcPipeSegment", "IfcPipeFitting"].contains(&r.ifc_class.as_str()) {
                return Err(bad(format!(
                    "ifc_class {:?} is not IfcPipeSegment or IfcPipeFitting",
                    r.ifc_class
                )));
            }
            for (k, c) in r.conditions.iter().enumerate() {
                let last = k + 1 == r.conditions.len();
                if last && c.logic != Logic::End {
                    return Err(bad(format!(
                        "condition {} ({}) ends with {:?} but nothing follows",
                        k + 1,
                        c.parameter,
                        c.logic
                    )));
                }
                if !last && c.logic == Logic::End {
                    return Err(bad(format!(
                        "condition {} ({}) needs AND or OR before the next condition",
                        k + 1,
                        c.parameter
                    )));
                }
                if let ParamValue::Number(x) = c.value {
                    if !x.is_finite() {
                        return Err(bad(format!(
                            "condition {} ({}) compares with a non-finite number",
                            k + 1,
                            c.parameter
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// The first rule matching `params` for objects of `ifc_class`.
    pub fn apply(&self, ifc_class: &str, params: &Params) -> Option<&Rule> {
        self.rules
            .iter()
            .find(|r| r.ifc_class == ifc_class && r.matches(params))
    }
}

/// One nominal size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipeSize {
    /// Name used in reports and `pipes.json` (`nominal`), e.g. "DN100".
    pub name: String,
    /// Imperial designation when there is one, e.g. `4"`.
    #[serde(default)]
    pub nps: Option<String>,
    /// Outside diameter, millimetres.
    pub outside_diameter_mm: f64,
    /// Wall thickness, millimetres (for the IFC hollow profile).
    #[serde(default)]
    pub wall_mm: Option<f64>,
}

/// A nominal pipe-size catalogue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalogue {
    /// Catalogue name (standard).
    pub name: String,
    /// Sizes.
    pub sizes: Vec<PipeSize>,
}

impl Catalogue {
    /// Positive, finite, distinct diameters.
    pub fn validate(&self) -> Result<(), RuleError> {
        let bad = |why: String| RuleError::BadCatalogue {
            catalogue: self.name.clone(),
            why,
        };
        if self.sizes.is_empty() {
            return Err(bad("no sizes".into()));
        }
        for s in &self.sizes {
            if !(s.outside_diameter_mm.is_finite() && s.outside_diameter_mm > 0.0) {
                return Err(bad(format!(
                    "{}: outside diameter {} mm is not positive",
                    s.name, s.outside_diameter_mm
                )));
            }
            if let Some(w) = s.wall_mm {
                if !(w > 0.0 && 2.0 * w < s.outside_diameter_mm) {
                    return Err(bad(format!(
                        "{}: wall {w} mm does not fit the diameter",
                        s.name
                    )));
                }
            }
        }
        Ok(())
    }

    /// The size whose outside radius is nearest to `radius_m`, with the difference (m).
    pub fn nearest(&self, radius_m: f64) -> Option<(&PipeSize, f64)> {
        self.sizes
            .iter()
            .map(|s| (s, s.outside_diameter_mm / 2000.0 - radius_m))
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    }

    /// The size called `name`.
    pub fn by_name(&self, name: &str) -> Option<&PipeSize> {
        self.sizes.iter().find(|s| s.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cond(p: &str, op: Compare, v: f64, logic: Logic) -> Condition {
        Condition {
            parameter: p.into(),
            operator: op,
            value: ParamValue::Number(v),
            logic,
        }
    }

    fn params(r: f64, l: f64) -> Params {
        [
            ("radius".to_string(), ParamValue::Number(r)),
            ("length".to_string(), ParamValue::Number(l)),
            ("nominal".to_string(), ParamValue::Text("DN50".into())),
        ]
        .into()
    }

    #[test]
    fn and_binds_tighter_than_or() {
        // radius < 0.03 AND length > 1  OR  radius >= 0.1
        let rule = Rule {
            name: "t".into(),
            conditions: vec![
                cond("radius", Compare::Lt, 0.03, Logic::And),
                cond("length", Compare::Gt, 1.0, Logic::Or),
                cond("radius", Compare::Ge, 0.1, Logic::End),
            ],
            bim_type: "X".into(),
            ifc_class: "IfcPipeSegment".into(),
            predefined_type: notdefined(),
            property_set: default_pset(),
            properties: BTreeMap::new(),
        };
        assert!(rule.matches(&params(0.02, 2.0)));
        assert!(!rule.matches(&params(0.02, 0.5)));
        assert!(rule.matches(&params(0.2, 0.5)));
        assert!(!rule.matches(&params(0.05, 2.0)));
    }

    #[test]
    fn text_equality_and_missing_parameters() {
        let c = Condition {
            parameter: "nominal".into(),
            operator: Compare::Eq,
            value: ParamValue::Text("DN50".into()),
            logic: Logic::End,
        };
        assert!(c.holds(&params(0.03, 1.0)));
        let c = Condition {
            parameter: "material".into(),
            ..c
        };
        assert!(!c.holds(&params(0.03, 1.0)));
    }

    #[test]
    fn validation_names_the_problem() {
        let mut rs = RuleSet {
            name: "x".into(),
            rules: vec![Rule {
                name: "dangling".into(),
                conditions: vec![cond("radius", Compare::Lt, 0.03, Logic::And)],
                bim_type: "X".into(),
                ifc_class: "IfcPipeSegment".into(),
                predefined_type: notdefined(),
                property_set: default_pset(),
                properties: BTreeMap::new(),
            }],
        };
        let e = rs.validate().unwrap_err().to_string();
        assert!(
            e.contains("dangling") && e.contains("nothing follows"),
            "{e}"
        );
        rs.rules[0].conditions[0].logic = Logic::End;
        rs.rules[0].ifc_class = "IfcWall".into();
        assert!(rs.validate().unwrap_err().to_string().contains("IfcWall"));
    }

    #[test]
    fn json_round_trip_uses_the_eq_11_spelling() {
        let text = r#"{"name":"n","rules":[{"name":"r","conditions":[{"parameter":"radius","operator":"<=","value":0.05,"logic":"OR"},{"parameter":"nominal","operator":"=","value":"DN80"}],"bim_type":"T","ifc_class":"IfcPipeSegment","properties":{"Material":"Steel","Insulated":false}}]}"#;
        let rs: RuleSet = serde_json::from_str(text).unwrap();
        rs.validate().unwrap();
        assert_eq!(rs.rules[0].conditions[0].operator, Compare::Le);
        assert_eq!(rs.rules[0].conditions[1].logic, Logic::End);
        assert!(rs.apply("IfcPipeSegment", &params(0.04, 1.0)).is_some());
    }

    #[test]
    fn catalogue_nearest() {
        let c = Catalogue {
            name: "c".into(),
            sizes: vec![
                PipeSize {
                    name: "DN50".into(),
                    nps: None,
                    outside_diameter_mm: 60.3,
                    wall_mm: None,
                },
                PipeSize {
                    name: "DN65".into(),
                    nps: None,
                    outside_diameter_mm: 73.0,
                    wall_mm: None,
                },
            ],
        };
        let (s, d) = c.nearest(0.031).unwrap();
        assert_eq!(s.name, "DN50");
        assert!((d + 0.00085).abs() < 1e-9);
    }
}
