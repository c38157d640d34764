use std::time::{Duration, SystemTime};

use nalgebra::{Point3, Vector3};

use super::*;

fn cloud(n: usize) -> PointCloud {
    PointCloud {
        points: (0..n)
            .map(|i| Point3::new(i as f32, -(i as f32), 0.5))
            .collect(),
        intensity: Some(vec![0.5; n]),
        rgb: None,
    }
}

fn pose(k: usize) -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(k as f64, 2.0, 1.3),
        Vector3::z() * (0.1 * k as f64),
    )
}

/// Saves stations `s1..=s{n}`, each started a second after the previous one.
fn filled(n: usize) -> (tempfile::TempDir, ScanStore, Vec<StationRecord>) {
    let dir = tempfile::tempdir().unwrap();
    let store = ScanStore::open(dir.path()).unwrap();
    let t0 = SystemTime::UNIX_EPOCH + Duration::from_secs(1_700_000_000);
    let records = (1..=n)
        .map(|k| {
            let started = t0 + Duration::from_secs(k as u64);
            store
                .save(
                    &format!("s{k}"),
                    &pose(k),
                    &ScanSettings::default(),
                    &cloud(10 * k),
                    started,
                    "test",
                )
                .unwrap()
        })
        .collect();
    (dir, store, records)
}

/// Equal up to the last digit JSON keeps of a float.
fn same(a: &[StationRecord], b: &[StationRecord]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(a, b)| {
            let mut a2 = a.clone();
            a2.pose = b.pose;
            a2.duration_s = b.duration_s;
            a2 == *b
                && (a.pose.translation.vector - b.pose.translation.vector).norm() < 1e-12
                && a.pose.rotation.angle_to(&b.pose.rotation) < 1e-12
                && (a.duration_s - b.duration_s).abs() < 1e-6
        })
}

#[test]
fn saved_stations_are_indexed_and_leave_no_temporary_files() {
    let (dir, store, saved) = filled(3);
    assert!(same(&store.records().unwrap(), &saved));
    assert_eq!(saved[1].point_count, 20);
    assert_eq!(saved[1].fields, ["x", "y", "z", "intensity"]);
    assert_eq!(saved[2].bounds_min, [0.0, -29.0, 0.5]);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn poses_keep_their_on_disk_layout() {
    let (_dir, store, saved) = filled(2);
    let text = std::fs::read_to_string(store.dir().join("station_s2.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let q = saved[1].pose.rotation.quaternion();
    let t = saved[1].pose.translation.vector;
    let on_disk: Vec<f64> = serde_json::from_value(v["pose"].clone()).unwrap();
    let expected = [t.x, t.y, t.z, q.i, q.j, q.k, q.w];
    assert_eq!(on_disk.len(), 7);
    for (a, b) in on_disk.iter().zip(expected) {
        assert!((a - b).abs() < 1e-15, "{on_disk:?} vs {expected:?}");
    }
    let back: StationRecord = serde_json::from_str(&text).unwrap();
    assert!((back.pose.translation.vector - t).norm() < 1e-12);
    assert!(back.pose.rotation.angle_to(&saved[1].pose.rotation) < 1e-12);
}

#[test]
fn a_corrupt_or_empty_index_is_rebuilt_from_the_station_records() {
    let (_dir, store, saved) = filled(4);
    // What the intact index holds: every persisted station, as read from disk.
    let persisted = store.records().unwrap();
    assert!(same(&persisted, &saved));
    let index = store.dir().join(INDEX_FILE);
    for broken in ["", "[{\"station_id\": \"s1\", \"uri\"", "[]", "not json"] {
        std::fs::write(&index, broken).unwrap();
        assert_eq!(store.records().unwrap(), persisted, "index {broken:?}");
    }
    std::fs::remove_file(&index).unwrap();
    assert_eq!(store.records().unwrap(), persisted, "missing index");
    // Rebuilding writes the index back; the next save goes on from it.
    std::fs::write(&index, "garbage").unwrap();
    assert_eq!(store.rebuild_index().unwrap(), persisted);
    let text = std::fs::read_to_string(&index).unwrap();
    let on_disk: Vec<StationRecord> = serde_json::from_str(&text).unwrap();
    assert_eq!(on_disk, persisted);
    std::fs::write(&index, "").unwrap();
    let fifth = store
        .save(
            "s5",
            &pose(5),
            &ScanSettings::default(),
            &cloud(3),
            SystemTime::now(),
            "test",
        )
        .unwrap();
    let mut expected = saved.clone();
    expected.push(fifth);
    assert!(same(&store.records().unwrap(), &expected));
}

#[test]
fn replaced_records_keep_their_place_and_bad_ids_are_refused() {
    let (_dir, store, saved) = filled(3);
    let mut moved = saved[0].clone();
    moved.pose = pose(9);
    store.replace_record(&moved).unwrap();
    let all = store.records().unwrap();
    assert_eq!(all[0].station_id, "s1");
    assert!((all[0].pose.translation.vector - pose(9).translation.vector).norm() < 1e-12);
    let mut unknown = saved[0].clone();
    unknown.station_id = "s9".into();
    assert!(store.replace_record(&unknown).is_err());
    for bad in ["", "../x", "a/b", &"x".repeat(65)] {
        assert!(validate_station_id(bad).is_err(), "{bad:?}");
    }
}
