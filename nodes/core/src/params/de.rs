//! serde's view of a parameter set: dotted names as nested maps, values as their ROS types.
//!
//! What it adds to plain YAML deserialization: errors name the parameter (with where its
//! value came from), integers read as doubles, and every value the target type reads is
//! marked, so names it does not know (skipped through `deserialize_ignored_any`) are
//! reported all at once afterwards instead of silently dropped.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Display;

use serde::de::{self, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;

use super::value::ParamValue;
use super::Given;

/// A deserialization error, named once the parameter it concerns is known.
#[derive(Debug)]
pub(crate) struct DeError {
    pub name: Option<String>,
    pub message: String,
    unknown: Option<String>,
}

impl Display for DeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: Display>(msg: T) -> Self {
        DeError {
            name: None,
            message: msg.to_string(),
            unknown: None,
        }
    }

    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        DeError {
            name: None,
            message: format!("unknown parameter (known here: {})", expected.join(", ")),
            unknown: Some(field.to_string()),
        }
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The parameter set as a tree of groups (dotted-name prefixes) and values.
pub(crate) enum Tree<'a> {
    Value(&'a Given),
    Group(BTreeMap<String, Tree<'a>>),
}

impl<'a> Tree<'a> {
    /// Builds the tree; a name that is both a value and a group is an error.
    pub fn build(given: &'a BTreeMap<String, Given>) -> Result<Self, DeError> {
        let mut root = BTreeMap::new();
        for (name, g) in given {
            let parts: Vec<&str> = name.split('.').collect();
            let mut level = &mut root;
            for (i, part) in parts.iter().enumerate() {
                let clash = || DeError {
                    name: Some(name.clone()),
                    message: format!(
                        "`{}` is given both as a value and as a group of parameters",
                        parts[..=i].join(".")
                    ),
                    unknown: None,
                };
                if i + 1 == parts.len() {
                    if level.contains_key(*part) {
                        return Err(clash());
                    }
                    level.insert(part.to_string(), Tree::Value(g));
                } else {
                    let e = level
                        .entry(part.to_string())
                        .or_insert_with(|| Tree::Group(BTreeMap::new()));
                    match e {
                        Tree::Group(m) => level = m,
                        Tree::Value(_) => return Err(clash()),
                    }
                }
            }
        }
        Ok(Tree::Group(root))
    }
}

/// What a deserialization learnt about names: which values were read (a name the target
/// does not know is skipped through `deserialize_ignored_any` and stays unread), which
/// field names the target types declared.
#[derive(Default)]
pub(crate) struct Seen {
    pub read: BTreeSet<String>,
    pub known: BTreeSet<String>,
}

/// Deserializes a group of the tree.
pub(crate) struct GroupDe<'t, 'a, 's> {
    pub map: &'t BTreeMap<String, Tree<'a>>,
    pub path: String,
    pub seen: &'s RefCell<Seen>,
}

impl GroupDe<'_, '_, '_> {
    fn name_error(&self, mut e: DeError) -> DeError {
        if e.name.is_none() {
            match e.unknown.take() {
                Some(field) => e.name = Some(join(&self.path, &field)),
                None if !self.path.is_empty() => e.name = Some(self.path.clone()),
                None => {}
            }
        }
        e
    }

    fn not_a_value(&self) -> DeError {
        DeError {
            name: Some(self.path.clone()),
            message: format!(
                "is a group of parameters ({}), not a single value",
                self.map
                    .keys()
                    .map(|k| format!("{}.{k}", self.path))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            unknown: None,
        }
    }
}

impl<'de> de::Deserializer<'de> for GroupDe<'_, '_, '_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        self.deserialize_map(visitor)
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        let access = GroupAccess {
            iter: self.map.iter(),
            pending: None,
            path: &self.path,
            seen: self.seen,
        };
        let out = visitor.visit_map(access);
        out.map_err(|e| self.name_error(e))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        {
            let mut seen = self.seen.borrow_mut();
            for f in fields {
                seen.known.insert(join(&self.path, f));
            }
        }
        self.deserialize_map(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_unit()
    }

    fn deserialize_bool<V: Visitor<'de>>(self, _v: V) -> Result<V::Value, DeError> {
        Err(self.not_a_value())
    }

    forward_to_deserialize_any! {
        i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf unit
        unit_struct seq tuple tuple_struct enum identifier
    }
}

struct GroupAccess<'t, 'a, 's, 'p> {
    iter: std::collections::btree_map::Iter<'t, String, Tree<'a>>,
    pending: Option<(&'t String, &'t Tree<'a>)>,
    path: &'p str,
    seen: &'s RefCell<Seen>,
}

impl<'de> de::MapAccess<'de> for GroupAccess<'_, '_, '_, '_> {
    type Error = DeError;

    fn next_key_seed<K: de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, DeError> {
        match self.iter.next() {
            None => Ok(None),
            Some((k, t)) => {
                self.pending = Some((k, t));
                seed.deserialize(k.as_str().into_deserializer()).map(Some)
            }
        }
    }

    fn next_value_seed<V: de::DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> Result<V::Value, DeError> {
        let (k, t) = self
            .pending
            .take()
            .ok_or_else(|| de::Error::custom("value asked before its key"))?;
        let path = join(self.path, k);
        match t {
            Tree::Group(map) => seed.deserialize(GroupDe {
                map,
                path,
                seen: self.seen,
            }),
            Tree::Value(g) => seed.deserialize(ValueDe {
                value: &g.value,
                given: Some(g),
                path,
                seen: self.seen,
            }),
        }
    }
}

/// Deserializes one value (or one element of an array value).
pub(crate) struct ValueDe<'v, 's> {
    pub value: &'v ParamValue,
    /// The whole given value (None for array elements, whose array was marked read).
    pub given: Option<&'v Given>,
    pub path: String,
    pub seen: &'s RefCell<Seen>,
}

impl ValueDe<'_, '_> {
    fn mark_read(&self) {
        if self.given.is_some() {
            self.seen.borrow_mut().read.insert(self.path.clone());
        }
    }

    fn name_error(&self, mut e: DeError) -> DeError {
        if e.name.is_none() {
            e.name = Some(self.path.clone());
            if let Some(g) = self.given {
                e.message = format!("{} (value {} from {})", e.message, g.value, g.source);
            }
        }
        e
    }

    fn seq<'de, V: Visitor<'de>>(
        &self,
        items: Vec<ParamValue>,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        let len = items.len();
        let mut access = SeqAccess {
            items: items.into_iter().enumerate(),
            path: &self.path,
            seen: self.seen,
        };
        let out = visitor
            .visit_seq(&mut access)
            .map_err(|e| self.name_error(e))?;
        // serde's fixed-size arrays stop reading at their length; more is an error here.
        let left = access.items.len();
        if left > 0 {
            return Err(self.name_error(de::Error::custom(format!(
                "{len} elements, expected {}",
                len - left
            ))));
        }
        Ok(out)
    }
}

impl<'de> de::Deserializer<'de> for ValueDe<'_, '_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        self.mark_read();
        let out = match self.value.clone() {
            ParamValue::Bool(b) => visitor.visit_bool(b),
            ParamValue::Integer(i) => visitor.visit_i64(i),
            ParamValue::Double(d) => visitor.visit_f64(d),
            ParamValue::String(s) => visitor.visit_string(s),
            ParamValue::BoolArray(v) => {
                return self.seq(v.into_iter().map(ParamValue::Bool).collect(), visitor)
            }
            ParamValue::IntegerArray(v) => {
                return self.seq(v.into_iter().map(ParamValue::Integer).collect(), visitor)
            }
            ParamValue::DoubleArray(v) => {
                return self.seq(v.into_iter().map(ParamValue::Double).collect(), visitor)
            }
            ParamValue::StringArray(v) => {
                return self.seq(v.into_iter().map(ParamValue::String).collect(), visitor)
            }
        };
        out.map_err(|e| self.name_error(e))
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match *self.value {
            // ROS YAML says `1` for a double as often as `1.0`.
            ParamValue::Integer(i) => {
                self.mark_read();
                visitor.visit_f64(i as f64).map_err(|e| self.name_error(e))
            }
            _ => self.deserialize_any(visitor),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        self.deserialize_f64(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        match self.value {
            ParamValue::String(s) => {
                self.mark_read();
                visitor
                    .visit_enum(s.as_str().into_deserializer())
                    .map_err(|e| self.name_error(e))
            }
            _ => self.deserialize_any(visitor),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_unit()
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, DeError> {
        self.mark_read();
        Err(self.name_error(de::Error::custom(format!(
            "is a group of parameters, set its members (`{}.<name>`)",
            self.path
        ))))
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string bytes byte_buf unit
        unit_struct seq tuple tuple_struct map identifier
    }
}

struct SeqAccess<'p, 's> {
    items: std::iter::Enumerate<std::vec::IntoIter<ParamValue>>,
    path: &'p str,
    seen: &'s RefCell<Seen>,
}

impl<'de> de::SeqAccess<'de> for SeqAccess<'_, '_> {
    type Error = DeError;

    fn next_element_seed<T: de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        let Some((i, item)) = self.items.next() else {
            return Ok(None);
        };
        seed.deserialize(ValueDe {
            value: &item,
            given: None,
            path: format!("{}[{i}]", self.path),
            seen: self.seen,
        })
        .map(Some)
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len())
    }
}
