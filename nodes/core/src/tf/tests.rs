use super::*;
use crate::pose::planar;
use crate::Pose2;
use nalgebra::{Point3, Vector3};

const S: i64 = 1_000_000_000;

fn tr(parent: &str, child: &str, ns: i64, x: f64, y: f64, yaw: f64) -> StampedTransform {
    StampedTransform {
        parent: parent.into(),
        child: child.into(),
        stamp_ns: ns,
        transform: Isometry3::new(Vector3::new(x, y, 0.0), Vector3::new(0.0, 0.0, yaw)),
    }
}

fn buffer(cache_time_s: f64, extrapolation_limit_s: f64) -> TfBuffer {
    TfBuffer::new(TfConfig {
        cache_time_s,
        extrapolation_limit_s,
        ..TfConfig::default()
    })
}

/// Inserts `parent_T_child` at `t` seconds.
fn put(tf: &mut TfBuffer, parent: &str, child: &str, t: f64, iso: Isometry3<f64>, st: bool) {
    tf.insert(
        StampedTransform {
            parent: parent.into(),
            child: child.into(),
            stamp_ns: ns_from_secs(t),
            transform: iso,
        },
        st,
    )
    .unwrap();
}

// From the runtime's buffer.

#[test]
fn chain_lookup_with_interpolation() {
    let mut b = buffer(10.0, 0.0);
    b.insert(tr("map", "odom", 0, 1.0, 0.0, 0.0), true).unwrap();
    b.insert(tr("odom", "base_link", S, 0.0, 0.0, 0.0), false)
        .unwrap();
    b.insert(
        tr(
            "odom",
            "base_link",
            3 * S,
            2.0,
            0.0,
            std::f64::consts::FRAC_PI_2,
        ),
        false,
    )
    .unwrap();
    b.insert(tr("base_link", "laser", 0, 0.3, 0.0, 0.0), true)
        .unwrap();
    // halfway: base at x=1, yaw 45 deg; laser 0.3 ahead along the heading
    let t = b.lookup("map", "laser", 2 * S).unwrap();
    let p = t * Point3::origin();
    let h = std::f64::consts::FRAC_PI_4;
    assert!((p.x - (1.0 + 1.0 + 0.3 * h.cos())).abs() < 1e-9, "{p}");
    assert!((p.y - 0.3 * h.sin()).abs() < 1e-9, "{p}");
    // inverse direction
    let back = b.lookup("laser", "map", 2 * S).unwrap();
    assert!(((back * t) * Point3::new(1.0, 2.0, 3.0) - Point3::new(1.0, 2.0, 3.0)).norm() < 1e-9);
    // latest = 3 s
    let latest = b.lookup("map", "base_link", 0).unwrap() * Point3::origin();
    assert!((latest.x - 3.0).abs() < 1e-9);
    // extrapolation refused, disconnected frames named
    let e = b.lookup("map", "laser", 5 * S).unwrap_err().to_string();
    assert!(e.contains("extrapolation"), "{e}");
    let e = b.lookup("map", "camera", 0).unwrap_err().to_string();
    assert!(e.contains("camera") && e.contains("not connected"), "{e}");
}

#[test]
fn history_is_bounded_and_bad_input_refused() {
    let mut b = buffer(1.0, 0.0);
    for i in 0..100 {
        b.insert(
            tr("odom", "base", i * 100_000_000, i as f64, 0.0, 0.0),
            false,
        )
        .unwrap();
    }
    assert!(b.lookup("odom", "base", 100_000_000).is_err());
    assert!(b.lookup("odom", "base", 9_500_000_000).is_ok());
    let mut bad = tr("a", "b", 0, f64::NAN, 0.0, 0.0);
    assert!(b.insert(bad.clone(), false).is_err());
    bad.parent = "b".into();
    assert!(b.insert(bad, false).is_err());
}

// From the obstacle mapper's buffer.

#[test]
fn chain_and_interpolation() {
    let mut tf = buffer(10.0, 0.05);
    put(&mut tf, "map", "odom", 0.0, planar(1.0, 0.0, 0.0), false);
    put(&mut tf, "map", "odom", 1.0, planar(1.0, 0.0, 0.0), false);
    put(
        &mut tf,
        "odom",
        "base_link",
        0.0,
        planar(0.0, 0.0, 0.0),
        false,
    );
    put(
        &mut tf,
        "odom",
        "base_link",
        1.0,
        planar(2.0, 0.0, std::f64::consts::FRAC_PI_2),
        false,
    );
    put(
        &mut tf,
        "base_link",
        "laser",
        0.0,
        planar(0.5, 0.0, 0.0),
        true,
    );
    let t = tf.lookup("map", "laser", ns_from_secs(0.5)).unwrap();
    let Pose2 { x, y, yaw } = Pose2::from_iso(&t);
    // base at (1+1, 0) yaw 45°, laser 0.5 m ahead.
    let c = std::f64::consts::FRAC_PI_4.cos() * 0.5;
    assert!(
        (x - (2.0 + c)).abs() < 1e-9 && (y - c).abs() < 1e-9,
        "{x} {y}"
    );
    assert!((yaw - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
    // Inverse direction.
    let inv = tf.lookup("laser", "map", ns_from_secs(0.5)).unwrap();
    assert!((inv * t).translation.vector.norm() < 1e-9);
    // Hold within the limit, fail beyond it.
    assert!(tf.lookup("map", "laser", ns_from_secs(1.04)).is_ok());
    assert!(matches!(
        tf.lookup("map", "laser", ns_from_secs(1.2)),
        Err(TfError::Extrapolation { .. })
    ));
    assert!(matches!(
        tf.lookup("map", "nowhere", ns_from_secs(0.5)),
        Err(TfError::UnknownFrame { .. })
    ));
    put(&mut tf, "world", "other", 0.0, planar(0.0, 0.0, 0.0), true);
    assert!(matches!(
        tf.lookup("map", "other", ns_from_secs(0.5)),
        Err(TfError::NotConnected { .. })
    ));
    assert_eq!(tf.latest_common_time("map", "laser"), Some(S));
}

#[test]
fn rejects_bad_transforms() {
    let mut tf = TfBuffer::default();
    let mut t = tr("a", "a", 0, 0.0, 0.0, 0.0);
    assert!(tf.insert(t.clone(), false).is_err());
    t.child = "b".into();
    t.transform = planar(f64::NAN, 0.0, 0.0);
    assert!(tf.insert(t.clone(), false).is_err());
    t.transform = planar(0.0, 0.0, 0.0);
    t.parent = String::new();
    assert!(tf.insert(t, false).is_err());
}

#[test]
fn out_of_order_samples_are_sorted() {
    let mut tf = buffer(10.0, 0.0);
    put(&mut tf, "map", "b", 1.0, planar(1.0, 0.0, 0.0), false);
    put(&mut tf, "map", "b", 0.0, planar(0.0, 0.0, 0.0), false);
    let x = tf
        .lookup("map", "b", ns_from_secs(0.25))
        .unwrap()
        .translation
        .x;
    assert!((x - 0.25).abs() < 1e-12);
}

// New with the one buffer.

#[test]
fn frames_are_capped_with_a_clear_error() {
    let mut tf = TfBuffer::new(TfConfig {
        max_frames: 3,
        ..TfConfig::default()
    });
    tf.insert(tr("map", "odom", S, 0.0, 0.0, 0.0), false)
        .unwrap();
    tf.insert(tr("odom", "base", S, 0.0, 0.0, 0.0), false)
        .unwrap();
    // Known frames still update.
    tf.insert(tr("map", "odom", 2 * S, 0.0, 0.0, 0.0), false)
        .unwrap();
    let e = tf
        .insert(tr("base", "laser", S, 0.0, 0.0, 0.0), true)
        .unwrap_err();
    assert!(matches!(e, TfError::TooManyFrames { limit: 3, .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("laser") && msg.contains("limit of 3 frames"),
        "{msg}"
    );
    assert_eq!(tf.frames(), ["base", "map", "odom"]);
    assert!(!tf.has_frame("laser"));
    assert_eq!(TfBuffer::default().config().max_frames, DEFAULT_MAX_FRAMES);
}

#[test]
fn loops_and_reparenting() {
    let mut tf = TfBuffer::default();
    tf.insert(tr("a", "b", 0, 1.0, 0.0, 0.0), true).unwrap();
    tf.insert(tr("b", "a", 0, 1.0, 0.0, 0.0), true).unwrap();
    tf.insert(tr("a", "c", 0, 1.0, 0.0, 0.0), true).unwrap();
    assert!(matches!(tf.lookup("c", "b", 0), Err(TfError::Loop(_))));
    // A new parent replaces the old edge: b now hangs off c.
    tf.insert(tr("c", "b", 0, 2.0, 0.0, 0.0), true).unwrap();
    tf.insert(tr("root", "a", 0, 0.0, 0.0, 0.0), true).unwrap();
    let x = tf.lookup("a", "b", 0).unwrap().translation.x;
    assert!((x - 3.0).abs() < 1e-12, "{x}");
}

#[test]
fn exact_samples_and_all_static_chains() {
    let mut tf = TfBuffer::default();
    put(&mut tf, "map", "odom", 1.0, planar(1.0, 0.0, 0.3), false);
    put(&mut tf, "map", "odom", 2.0, planar(2.0, 0.0, 0.1), false);
    put(&mut tf, "map", "odom", 3.0, planar(3.0, 0.0, 0.2), false);
    assert_eq!(
        tf.lookup("map", "odom", 2 * S).unwrap(),
        planar(2.0, 0.0, 0.1)
    );
    put(&mut tf, "odom", "base", 0.0, planar(0.5, 0.0, 0.0), true);
    assert_eq!(tf.latest_common_time("odom", "base"), Some(i64::MAX));
    assert_eq!(tf.latest_common_time("map", "base"), Some(3 * S));
    assert!(tf.lookup("odom", "base", 0).is_ok());
    assert!(tf.lookup("odom", "base", 123 * S).is_ok());
    assert_eq!(tf.latest_common_time("map", "elsewhere"), None);
}
