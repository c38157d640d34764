//! RIHS01 type hashes (`topic_type_hash` in bags, the type hash rmw announces in Jazzy):
//! SHA-256 of the type description JSON exactly as `rosidl_generator_type_description`
//! builds it (`calculate_type_hash`: default values removed, referenced types sorted by
//! name, `json.dumps` with `', '`/`': '` separators).

use crate::{type_info, FieldInfo, Shape};
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// `FieldType` ids of the primitives (type_description_interfaces/msg/FieldType.msg).
fn base_id(base: &str, bounded_string: bool) -> Option<u8> {
    Some(match base {
        "int8" => 2,
        "uint8" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "char" => 13,
        "bool" => 15,
        "byte" => 16,
        "string" if bounded_string => 21,
        "string" => 17,
        _ => return None,
    })
}

fn field_json(out: &mut String, f: &FieldInfo) {
    let (id, nested) = match base_id(f.base, f.string_bound.is_some()) {
        Some(id) => (id, ""),
        None => (1, f.base),
    };
    let (offset, capacity) = match f.shape {
        Shape::Scalar => (0, 0),
        Shape::Fixed(n) => (48, n),
        Shape::Bounded(n) => (96, n),
        Shape::Unbounded => (144, 0),
    };
    let _ = write!(
        out,
        "{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {capacity}, \"string_capacity\": {}, \"nested_type_name\": \"{nested}\"}}}}",
        f.name,
        u32::from(id) + offset,
        f.string_bound.unwrap_or(0)
    );
}

fn description_json(out: &mut String, type_name: &str, fields: &[FieldInfo]) {
    let _ = write!(out, "{{\"type_name\": \"{type_name}\", \"fields\": [");
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        field_json(out, f);
    }
    out.push_str("]}");
}

/// The RIHS01 hash of a generated type (`RIHS01_<64 hex>`), `None` for an unknown type.
pub fn type_hash(type_name: &str) -> Option<String> {
    let root = type_info(type_name)?;
    let mut refs = BTreeSet::new();
    let mut queue: Vec<&str> = root
        .fields
        .iter()
        .filter(|f| base_id(f.base, false).is_none())
        .map(|f| f.base)
        .collect();
    while let Some(t) = queue.pop() {
        if refs.insert(t) {
            let info = type_info(t)?;
            queue.extend(
                info.fields
                    .iter()
                    .filter(|f| base_id(f.base, false).is_none())
                    .map(|f| f.base),
            );
        }
    }
    let mut json = String::from("{\"type_description\": ");
    description_json(&mut json, root.type_name, root.fields);
    json.push_str(", \"referenced_type_descriptions\": [");
    for (i, t) in refs.iter().enumerate() {
        if i > 0 {
            json.push_str(", ");
        }
        let info = type_info(t)?;
        description_json(&mut json, info.type_name, info.fields);
    }
    json.push_str("]}");
    let digest = Sha256::digest(json.as_bytes());
    let mut hex = String::with_capacity(7 + 64);
    hex.push_str("RIHS01_");
    for b in digest {
        let _ = write!(hex, "{b:02x}");
    }
    Some(hex)
}

#[cfg(test)]
mod tests {
    use super::type_hash;

    /// Hashes that Jazzy's rosidl generated: from real rosbag2 recordings in
    /// ../shared/data/mcap/real (topic_type_hash / type_description_hash) and from
    /// rosidl-generated `*__description.c` files. The every-type bag test also has rosbags
    /// check the hash of every standard type against its own Jazzy store.
    #[test]
    fn matches_rosidl() {
        for (t, h) in [
            (
                "rcl_interfaces/msg/Log",
                "e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac",
            ),
            (
                "rcl_interfaces/msg/ParameterEvent",
                "043e627780fcad87a22d225bc2a037361dba713fca6a6b9f4b869a5aa0393204",
            ),
            (
                "nav_msgs/msg/Odometry",
                "3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
            ),
            (
                "tf2_msgs/msg/TFMessage",
                "e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
            ),
            (
                "builtin_interfaces/msg/Time",
                "b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
            ),
            (
                "geometry_msgs/msg/Point",
                "6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
            ),
            (
                "geometry_msgs/msg/Quaternion",
                "8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
            ),
            // rosbags 0.11.9's ros2_jazzy store (it refuses a bag whose hash differs)
            (
                "std_msgs/msg/Char",
                "8914cecc0520f475fc3f8767a9f9e529341a75440e1b184a7e152195b2ffce5f",
            ),
        ] {
            assert_eq!(type_hash(t).unwrap(), format!("RIHS01_{h}"), "{t}");
        }
        assert_eq!(type_hash("nope/msg/X"), None);
    }
}
