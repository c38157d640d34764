//! Deterministic pseudo-random values of any generated type, as JSON (see [`crate::json_to_cdr`]).
//!
//! Used by cross-check tests and fuzz seeds: every field gets a value of its exact IDL type
//! (strings respect their bound, fixed arrays their size, floats are exactly representable
//! in float32 so they survive any encoder unchanged).

use crate::{type_info, Shape};
use serde_json::{json, Value};

/// A small deterministic generator (xorshift64*), so tests need no RNG crate.
#[derive(Debug, Clone)]
pub struct SampleRng(u64);

impl SampleRng {
    /// Seeded generator; any seed works.
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
}

/// A sample value of `type_name` (`pkg/msg/Name` etc.), or `None` for an unknown type.
/// Sequences get 0..=`max_len` elements.
pub fn sample_json(type_name: &str, rng: &mut SampleRng, max_len: usize) -> Option<Value> {
    let info = type_info(type_name)?;
    let mut obj = serde_json::Map::new();
    for f in info.fields {
        let n = match f.shape {
            Shape::Scalar => None,
            Shape::Fixed(n) => Some(n),
            Shape::Unbounded => Some(rng.below(max_len as u64 + 1) as usize),
            Shape::Bounded(b) => Some(rng.below(b.min(max_len) as u64 + 1) as usize),
        };
        let v = match n {
            None => sample_elem(f.base, f.string_bound, rng, max_len)?,
            Some(n) => Value::Array(
                (0..n)
                    .map(|_| sample_elem(f.base, f.string_bound, rng, max_len))
                    .collect::<Option<Vec<_>>>()?,
            ),
        };
        obj.insert(f.name.to_string(), v);
    }
    Some(Value::Object(obj))
}

fn sample_elem(
    base: &str,
    bound: Option<usize>,
    rng: &mut SampleRng,
    max_len: usize,
) -> Option<Value> {
    let r = rng.next_u64();
    Some(match base {
        "bool" => json!(r & 1 == 1),
        "byte" | "char" | "uint8" => json!(r as u8),
        "int8" => json!(r as i8),
        "int16" => json!(r as i16),
        "uint16" => json!(r as u16),
        "int32" => json!(r as i32),
        "uint32" => json!(r as u32),
        "int64" => json!(r as i64),
        "uint64" => json!(r),
        // k/16 with |k| < 2^20: exact in float32 and float64.
        "float32" | "float64" => json!(((r % (1 << 21)) as f64 - (1 << 20) as f64) / 16.0),
        "string" => {
            let len = rng.below(bound.unwrap_or(12).min(12) as u64 + 1) as usize;
            let s: String = (0..len)
                .map(|_| (b'a' + rng.below(26) as u8) as char)
                .collect();
            json!(s)
        }
        named => sample_json(named, rng, max_len)?,
    })
}
