//! XCDR1 (plain CDR) encoding as ROS 2 rmw layers put on the wire and rosbag2 stores.
//!
//! Layout rules: a 4-byte encapsulation header (`00 01 00 00` = little-endian), then the
//! fields in order, every primitive aligned to its own size (1/2/4/8) relative to the first
//! byte after the header; `string` = `u32` length including the NUL + bytes + NUL;
//! `T[]` = `u32` count + elements; `T[N]` = elements only; nested structs add nothing.
//!
//! Decoding takes untrusted bytes: every length is checked against the remaining buffer
//! before anything is allocated, and every failure is a [`CdrError`] naming the offset.
//! Both byte orders are decoded; encoding always writes little-endian.

use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};
use serde::ser::{self, Serialize};

/// Encapsulation header for XCDR1 little-endian, options 0.
pub const ENCAPSULATION_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// What went wrong while encoding or decoding CDR. Offsets count from the first byte after
/// the encapsulation header (the CDR alignment origin).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CdrError {
    /// The buffer ends before the value does.
    #[error("CDR data truncated: need {needed} bytes at offset {offset}, only {available} left")]
    Truncated {
        /// Bytes the next value needs.
        needed: usize,
        /// Where it starts.
        offset: usize,
        /// Bytes left in the buffer.
        available: usize,
    },
    /// Shorter than the 4-byte encapsulation header.
    #[error("CDR data has no encapsulation header ({0} bytes)")]
    NoHeader(usize),
    /// An encapsulation kind bimscan does not decode (XCDR2, PL_CDR...).
    #[error("unsupported CDR encapsulation {0:02x?} (only XCDR1 CDR_LE 00 01 / CDR_BE 00 00)")]
    UnsupportedEncapsulation([u8; 2]),
    /// A sequence or string length larger than the rest of the buffer.
    #[error("CDR length {length} at offset {offset} exceeds the {remaining} bytes left")]
    LengthTooLarge {
        /// Length read from the data.
        length: u64,
        /// Where the length field was.
        offset: usize,
        /// Bytes left after it.
        remaining: usize,
    },
    /// A `bool` byte other than 0 or 1.
    #[error("invalid bool byte {value} at offset {offset}")]
    InvalidBool {
        /// The byte.
        value: u8,
        /// Its offset.
        offset: usize,
    },
    /// A string without its terminating NUL.
    #[error("string at offset {offset} is not NUL-terminated")]
    MissingNul {
        /// Offset of the string's length field.
        offset: usize,
    },
    /// A string that is not UTF-8.
    #[error("string at offset {offset} is not valid UTF-8")]
    InvalidUtf8 {
        /// Offset of the string's length field.
        offset: usize,
    },
    /// A string to encode holds a NUL byte (C/C++ peers would cut it there).
    #[error("string to encode contains a NUL byte")]
    NulInString,
    /// A sequence or string longer than CDR's `u32` length field allows.
    #[error("sequence or string of {0} elements is too long for CDR")]
    TooLong(usize),
    /// More bytes after the value than alignment padding explains.
    #[error("{0} bytes left over after the value (more than padding): wrong type or layout")]
    TrailingBytes(usize),
    /// A serde construct that has no CDR form in ROS 2 messages.
    #[error("serde construct `{0}` has no ROS 2 CDR representation")]
    Unsupported(&'static str),
    /// Error raised by a type's own Serialize/Deserialize impl.
    #[error("{0}")]
    Custom(String),
}

impl ser::Error for CdrError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        CdrError::Custom(msg.to_string())
    }
}

impl de::Error for CdrError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        CdrError::Custom(msg.to_string())
    }
}

/// Encodes a value as CDR with the little-endian encapsulation header.
pub fn to_vec<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, CdrError> {
    let mut buf = Vec::with_capacity(64);
    to_writer(&mut buf, value)?;
    Ok(buf)
}

/// Appends the encapsulation header and the CDR encoding of `value` to `buf`.
pub fn to_writer<T: Serialize + ?Sized>(buf: &mut Vec<u8>, value: &T) -> Result<(), CdrError> {
    buf.extend_from_slice(&ENCAPSULATION_LE);
    let origin = buf.len();
    value.serialize(&mut Serializer { buf, origin })
}

/// Decodes a value from CDR bytes that start with the encapsulation header.
pub fn from_slice<'de, T: serde::Deserialize<'de>>(bytes: &'de [u8]) -> Result<T, CdrError> {
    from_slice_consumed(bytes).map(|(v, _)| v)
}

/// Like [`from_slice`], also returning how many bytes after the header the value used
/// (trailing bytes are allowed: rmw implementations pad samples to a multiple of 4).
pub fn from_slice_consumed<'de, T: serde::Deserialize<'de>>(
    bytes: &'de [u8],
) -> Result<(T, usize), CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::NoHeader(bytes.len()));
    }
    let big_endian = match [bytes[0], bytes[1]] {
        [0x00, 0x01] => false,
        [0x00, 0x00] => true,
        other => return Err(CdrError::UnsupportedEncapsulation(other)),
    };
    let mut d = Deserializer {
        data: &bytes[4..],
        pos: 0,
        big_endian,
    };
    let v = T::deserialize(&mut d)?;
    Ok((v, d.pos))
}

struct Serializer<'a> {
    buf: &'a mut Vec<u8>,
    origin: usize,
}

impl Serializer<'_> {
    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - self.origin;
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }
    fn len_prefix(&mut self, len: usize) -> Result<(), CdrError> {
        let l = u32::try_from(len).map_err(|_| CdrError::TooLong(len))?;
        self.align(4);
        self.buf.extend_from_slice(&l.to_le_bytes());
        Ok(())
    }
}

macro_rules! ser_prim {
    ($fn:ident, $t:ty) => {
        fn $fn(self, v: $t) -> Result<(), CdrError> {
            self.align(std::mem::size_of::<$t>());
            self.buf.extend_from_slice(&v.to_le_bytes());
            Ok(())
        }
    };
}

impl ser::Serializer for &mut Serializer<'_> {
    type Ok = ();
    type Error = CdrError;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = ser::Impossible<(), CdrError>;
    type SerializeMap = ser::Impossible<(), CdrError>;
    type SerializeStruct = Self;
    type SerializeStructVariant = ser::Impossible<(), CdrError>;

    fn serialize_bool(self, v: bool) -> Result<(), CdrError> {
        self.buf.push(u8::from(v));
        Ok(())
    }
    ser_prim!(serialize_i8, i8);
    ser_prim!(serialize_i16, i16);
    ser_prim!(serialize_i32, i32);
    ser_prim!(serialize_i64, i64);
    ser_prim!(serialize_u8, u8);
    ser_prim!(serialize_u16, u16);
    ser_prim!(serialize_u32, u32);
    ser_prim!(serialize_u64, u64);
    ser_prim!(serialize_f32, f32);
    ser_prim!(serialize_f64, f64);

    fn serialize_char(self, _: char) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("char"))
    }
    fn serialize_str(self, v: &str) -> Result<(), CdrError> {
        if v.as_bytes().contains(&0) {
            return Err(CdrError::NulInString);
        }
        self.len_prefix(v.len() + 1)?;
        self.buf.extend_from_slice(v.as_bytes());
        self.buf.push(0);
        Ok(())
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<(), CdrError> {
        self.len_prefix(v.len())?;
        self.buf.extend_from_slice(v);
        Ok(())
    }
    fn serialize_none(self) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("Option"))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _: &T) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("Option"))
    }
    fn serialize_unit(self) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("unit"))
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("unit struct"))
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("enum"))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), CdrError> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), CdrError> {
        Err(CdrError::Unsupported("enum"))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self, CdrError> {
        let len = len.ok_or(CdrError::Unsupported("sequence of unknown length"))?;
        self.len_prefix(len)?;
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, CdrError> {
        Ok(self)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, CdrError> {
        Ok(self)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, CdrError> {
        Err(CdrError::Unsupported("enum"))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, CdrError> {
        Err(CdrError::Unsupported("map"))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, CdrError> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, CdrError> {
        Err(CdrError::Unsupported("enum"))
    }
}

impl ser::SerializeSeq for &mut Serializer<'_> {
    type Ok = ();
    type Error = CdrError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CdrError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), CdrError> {
        Ok(())
    }
}

impl ser::SerializeTuple for &mut Serializer<'_> {
    type Ok = ();
    type Error = CdrError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CdrError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), CdrError> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for &mut Serializer<'_> {
    type Ok = ();
    type Error = CdrError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CdrError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), CdrError> {
        Ok(())
    }
}

impl ser::SerializeStruct for &mut Serializer<'_> {
    type Ok = ();
    type Error = CdrError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        _: &'static str,
        v: &T,
    ) -> Result<(), CdrError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), CdrError> {
        Ok(())
    }
}

struct Deserializer<'de> {
    data: &'de [u8],
    pos: usize,
    big_endian: bool,
}

impl<'de> Deserializer<'de> {
    fn align(&mut self, n: usize) -> Result<(), CdrError> {
        let pad = (n - self.pos % n) % n;
        self.take(pad).map(|_| ())
    }
    fn take(&mut self, n: usize) -> Result<&'de [u8], CdrError> {
        let available = self.data.len() - self.pos;
        if n > available {
            return Err(CdrError::Truncated {
                needed: n,
                offset: self.pos,
                available,
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn prim<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        self.align(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        if self.big_endian {
            a.reverse();
        }
        Ok(a)
    }
    /// Reads a `u32` length and checks that `length * min_elem_size` bytes remain.
    fn length(&mut self, min_elem_size: usize) -> Result<(usize, usize), CdrError> {
        self.align(4)?;
        let offset = self.pos;
        let len = u32::from_le_bytes(self.prim::<4>()?) as usize;
        let remaining = self.data.len() - self.pos;
        if len.saturating_mul(min_elem_size) > remaining {
            return Err(CdrError::LengthTooLarge {
                length: len as u64,
                offset,
                remaining,
            });
        }
        Ok((len, offset))
    }
    fn read_str(&mut self) -> Result<&'de str, CdrError> {
        let (len, offset) = self.length(1)?;
        if len == 0 {
            // Not what rmw writes, but some encoders emit 0 for "".
            return Ok("");
        }
        let raw = self.take(len)?;
        let (body, nul) = raw.split_at(len - 1);
        if nul != [0] {
            return Err(CdrError::MissingNul { offset });
        }
        std::str::from_utf8(body).map_err(|_| CdrError::InvalidUtf8 { offset })
    }
}

macro_rules! de_prim {
    ($fn:ident, $visit:ident, $t:ty) => {
        fn $fn<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
            v.$visit(<$t>::from_le_bytes(
                self.prim::<{ std::mem::size_of::<$t>() }>()?,
            ))
        }
    };
}

impl<'de> de::Deserializer<'de> for &mut Deserializer<'de> {
    type Error = CdrError;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported(
            "self-describing data (CDR needs the type)",
        ))
    }
    fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
        let offset = self.pos;
        match self.take(1)?[0] {
            0 => v.visit_bool(false),
            1 => v.visit_bool(true),
            value => Err(CdrError::InvalidBool { value, offset }),
        }
    }
    de_prim!(deserialize_i8, visit_i8, i8);
    de_prim!(deserialize_i16, visit_i16, i16);
    de_prim!(deserialize_i32, visit_i32, i32);
    de_prim!(deserialize_i64, visit_i64, i64);
    de_prim!(deserialize_u8, visit_u8, u8);
    de_prim!(deserialize_u16, visit_u16, u16);
    de_prim!(deserialize_u32, visit_u32, u32);
    de_prim!(deserialize_u64, visit_u64, u64);
    de_prim!(deserialize_f32, visit_f32, f32);
    de_prim!(deserialize_f64, visit_f64, f64);

    fn deserialize_char<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("char"))
    }
    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
        v.visit_borrowed_str(self.read_str()?)
    }
    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
        self.deserialize_str(v)
    }
    fn deserialize_bytes<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
        let (len, _) = self.length(1)?;
        v.visit_borrowed_bytes(self.take(len)?)
    }
    fn deserialize_byte_buf<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
        self.deserialize_bytes(v)
    }
    fn deserialize_option<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("Option"))
    }
    fn deserialize_unit<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("unit"))
    }
    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: V,
    ) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("unit struct"))
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        v: V,
    ) -> Result<V::Value, CdrError> {
        v.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, CdrError> {
        // Every element of a ROS type takes at least one byte, so the count is bounded by
        // the bytes left: a forged count cannot make serde preallocate gigabytes.
        let (len, _) = self.length(1)?;
        v.visit_seq(Elements {
            de: self,
            left: len,
        })
    }
    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, v: V) -> Result<V::Value, CdrError> {
        v.visit_seq(Elements {
            de: self,
            left: len,
        })
    }
    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        len: usize,
        v: V,
    ) -> Result<V::Value, CdrError> {
        v.visit_seq(Elements {
            de: self,
            left: len,
        })
    }
    fn deserialize_map<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("map"))
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, CdrError> {
        v.visit_seq(Elements {
            de: self,
            left: fields.len(),
        })
    }
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("enum"))
    }
    fn deserialize_identifier<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("identifier"))
    }
    fn deserialize_ignored_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CdrError> {
        Err(CdrError::Unsupported("ignored_any"))
    }
    fn is_human_readable(&self) -> bool {
        false
    }
}

struct Elements<'a, 'de> {
    de: &'a mut Deserializer<'de>,
    left: usize,
}

impl<'de> SeqAccess<'de> for Elements<'_, 'de> {
    type Error = CdrError;
    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, CdrError> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(&mut *self.de).map(Some)
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.left)
    }
}

/// serde adapter for fixed-size arrays `T[N]` of any `N` (serde's own impls stop at 32):
/// encoded as a tuple, i.e. the elements without a length, as CDR wants.
pub mod fixed_array {
    use serde::de::{self, Deserialize, Deserializer, SeqAccess, Visitor};
    use serde::ser::{Serialize, SerializeTuple, Serializer};
    use std::marker::PhantomData;

    /// Serializes `[T; N]` as an `N`-tuple.
    pub fn serialize<S: Serializer, T: Serialize, const N: usize>(
        a: &[T; N],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(N)?;
        for x in a {
            t.serialize_element(x)?;
        }
        t.end()
    }

    /// Deserializes an `N`-tuple into `[T; N]`.
    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(
        d: D,
    ) -> Result<[T; N], D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for V<T, N> {
            type Value = [T; N];
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of {N} elements")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
                let mut items = Vec::with_capacity(N);
                while let Some(x) = seq.next_element()? {
                    if items.len() == N {
                        return Err(de::Error::invalid_length(N + 1, &self));
                    }
                    items.push(x);
                }
                let got = items.len();
                items
                    .try_into()
                    .map_err(|_| de::Error::invalid_length(got, &self))
            }
        }
        d.deserialize_tuple(N, V::<T, N>(PhantomData))
    }
}
