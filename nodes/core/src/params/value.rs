//! One ROS 2 parameter value (the `rcl_interfaces/ParameterValue` variants) and how YAML
//! text becomes one.

use serde_yaml::Value;

/// A ROS 2 parameter value (the rcl_interfaces/ParameterValue variants).
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// bool.
    Bool(bool),
    /// int64.
    Integer(i64),
    /// float64.
    Double(f64),
    /// string.
    String(String),
    /// bool[].
    BoolArray(Vec<bool>),
    /// int64[].
    IntegerArray(Vec<i64>),
    /// float64[].
    DoubleArray(Vec<f64>),
    /// string[].
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The ROS type name of the value, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamValue::Bool(_) => "bool",
            ParamValue::Integer(_) => "integer",
            ParamValue::Double(_) => "double",
            ParamValue::String(_) => "string",
            ParamValue::BoolArray(_) => "bool array",
            ParamValue::IntegerArray(_) => "integer array",
            ParamValue::DoubleArray(_) => "double array",
            ParamValue::StringArray(_) => "string array",
        }
    }

    /// Converts a YAML value (scalar or homogeneous list); an empty list is a string array
    /// (it reads as any empty array).
    pub fn from_yaml(v: &Value) -> Result<Self, String> {
        Ok(match v {
            Value::Bool(b) => ParamValue::Bool(*b),
            Value::Number(n) => match n.as_i64() {
                Some(i) => ParamValue::Integer(i),
                None => ParamValue::Double(n.as_f64().ok_or("number out of range")?),
            },
            Value::String(s) => ParamValue::String(s.clone()),
            Value::Sequence(items) => {
                if items.is_empty() {
                    return Ok(ParamValue::StringArray(vec![]));
                }
                if items.iter().all(|i| i.is_bool()) {
                    ParamValue::BoolArray(items.iter().filter_map(Value::as_bool).collect())
                } else if items.iter().all(|i| i.as_i64().is_some()) {
                    ParamValue::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
                } else if items.iter().all(|i| i.is_number()) {
                    ParamValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
                } else if items.iter().all(|i| i.is_string()) {
                    ParamValue::StringArray(
                        items
                            .iter()
                            .filter_map(|i| i.as_str().map(String::from))
                            .collect(),
                    )
                } else {
                    return Err(format!("list mixes types: {v:?}"));
                }
            }
            Value::Null => return Err("empty value".into()),
            Value::Mapping(_) => return Err("a mapping is not a parameter value".into()),
            Value::Tagged(t) => return Self::from_yaml(&t.value),
        })
    }

    /// The value as YAML (for documents that keep YAML trees, e.g. pipeline files).
    pub fn to_yaml(&self) -> Value {
        fn seq<T: Into<Value> + Clone>(v: &[T]) -> Value {
            Value::Sequence(v.iter().cloned().map(Into::into).collect())
        }
        match self {
            ParamValue::Bool(b) => Value::Bool(*b),
            ParamValue::Integer(i) => (*i).into(),
            ParamValue::Double(d) => (*d).into(),
            ParamValue::String(s) => Value::String(s.clone()),
            ParamValue::BoolArray(v) => seq(v),
            ParamValue::IntegerArray(v) => seq(v),
            ParamValue::DoubleArray(v) => seq(v),
            ParamValue::StringArray(v) => seq(v),
        }
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Bool(v) => write!(f, "{v}"),
            ParamValue::Integer(v) => write!(f, "{v}"),
            ParamValue::Double(v) => write!(f, "{v}"),
            ParamValue::String(v) => write!(f, "{v:?}"),
            ParamValue::BoolArray(v) => write!(f, "{v:?}"),
            ParamValue::IntegerArray(v) => write!(f, "{v:?}"),
            ParamValue::DoubleArray(v) => write!(f, "{v:?}"),
            ParamValue::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}
