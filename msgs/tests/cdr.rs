//! CDR known answers written out by hand from the XCDR1 rules, and robustness against
//! untrusted bytes (truncation, corruption, forged lengths): errors, never panics.

use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::cdr::CdrError;
use bimscan_msgs::geometry_msgs::{Point, Pose, PoseStamped, PoseWithCovariance, Quaternion};
use bimscan_msgs::sample::{sample_json, SampleRng};
use bimscan_msgs::std_msgs::{Empty, Header, String as RosString};
use bimscan_msgs::{decode, encode, json_to_cdr, sensor_msgs, ALL_TYPES};

#[test]
fn string_known_answer() {
    let m = RosString { data: "hi".into() };
    assert_eq!(encode(&m).unwrap(), [0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0]);
    assert_eq!(
        decode::<RosString>(&[0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0]).unwrap(),
        m
    );
}

#[test]
fn empty_has_one_byte() {
    assert_eq!(encode(&Empty::default()).unwrap(), [0, 1, 0, 0, 0]);
}

#[test]
fn float64_aligns_to_8_after_the_header() {
    // header: sec 1, nanosec 2, frame "ab" (len 3 + NUL) ends at offset 15, so position.x
    // starts at 16 (offsets count from after the encapsulation header).
    let m = PoseStamped {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "ab".into(),
        },
        pose: Pose {
            position: Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            orientation: Quaternion::default(),
        },
    };
    let mut want = vec![
        0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, b'a', b'b', 0, 0,
    ];
    for v in [1.0f64, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0] {
        want.extend_from_slice(&v.to_le_bytes());
    }
    assert_eq!(encode(&m).unwrap(), want);
    assert_eq!(decode::<PoseStamped>(&want).unwrap(), m);
}

#[test]
fn fixed_arrays_have_no_length_prefix() {
    let mut m = PoseWithCovariance::default();
    m.covariance[35] = 7.0;
    let b = encode(&m).unwrap();
    assert_eq!(b.len(), 4 + 7 * 8 + 36 * 8);
    assert_eq!(&b[b.len() - 8..], 7.0f64.to_le_bytes());
    assert_eq!(decode::<PoseWithCovariance>(&b).unwrap(), m);
}

#[test]
fn big_endian_input_decodes() {
    let be = [0, 0, 0, 0, 0, 0, 0, 3, b'h', b'i', 0];
    assert_eq!(decode::<RosString>(&be).unwrap().data, "hi");
}

#[test]
fn bad_headers_and_forged_lengths_are_named() {
    assert_eq!(
        decode::<RosString>(&[0, 1]).unwrap_err(),
        CdrError::NoHeader(2)
    );
    assert_eq!(
        decode::<RosString>(&[0, 7, 0, 0, 1, 0, 0, 0, 0]).unwrap_err(),
        CdrError::UnsupportedEncapsulation([0, 7])
    );
    let forged = [0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff, b'x'];
    assert!(matches!(
        decode::<RosString>(&forged),
        Err(CdrError::LengthTooLarge {
            length: 0xffff_ffff,
            ..
        })
    ));
    let no_nul = [0, 1, 0, 0, 2, 0, 0, 0, b'h', b'i'];
    assert_eq!(
        decode::<RosString>(&no_nul).unwrap_err(),
        CdrError::MissingNul { offset: 0 }
    );
    // A PointCloud2 claiming 4 G fields must fail on the length, not try to allocate.
    let mut pc = encode(&sensor_msgs::PointCloud2::default()).unwrap();
    // header: stamp 8 + frame len 4 + NUL 1 -> pad to 16, height 4, width 4 -> fields count at 24
    pc[4 + 24..4 + 28].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        decode::<sensor_msgs::PointCloud2>(&pc),
        Err(CdrError::LengthTooLarge { .. })
    ));
    assert_eq!(
        encode(&RosString {
            data: "a\0b".into()
        })
        .unwrap_err(),
        CdrError::NulInString
    );
}

/// Every prefix of every type's encoding is an error (never a panic), and byte flips are
/// handled without panicking.
#[test]
fn truncated_and_corrupted_bytes_never_panic() {
    let mut rng = SampleRng::new(7);
    for info in ALL_TYPES {
        let v = sample_json(info.type_name, &mut rng, 3).unwrap();
        let bytes = json_to_cdr(info.type_name, &v).unwrap();
        for cut in 0..bytes.len() {
            // The last byte always belongs to a field (no trailing padding is written), so
            // every strict prefix must fail.
            assert!(
                bimscan_msgs::cdr_to_json(info.type_name, &bytes[..cut]).is_err(),
                "{} cut at {cut}",
                info.type_name
            );
        }
        let mut m = bytes.clone();
        for _ in 0..64 {
            let i = (rng.next_u64() as usize) % m.len();
            m[i] ^= 1 << (rng.next_u64() % 8);
            let _ = bimscan_msgs::cdr_to_json(info.type_name, &m);
        }
    }
}
