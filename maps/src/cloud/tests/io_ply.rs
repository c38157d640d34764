//! PLY and XYZ I/O: round trips in every encoding, hand-written headers, real files, broken input.

use super::common::{pointcloud_dir, rng};
use crate::cloud::io::ply::{
    parse_ply, read_ply, read_ply_with, write_ply, PlyEncoding, PlyWriteOptions,
};
use crate::cloud::io::xyz::{parse_xyz, write_xyz};
use crate::cloud::io::{read_cloud, CloudFormat};
use crate::cloud::{CloudError, PointCloud};
use nalgebra::{Point3, Vector3};
use rand::Rng;

fn sample_cloud(n: usize) -> PointCloud {
    let mut r = rng(7);
    PointCloud {
        points: (0..n)
            .map(|_| {
                Point3::new(
                    r.gen_range(-5.0..5.0),
                    r.gen_range(-5.0..5.0),
                    r.gen_range(0.0..3.0),
                )
            })
            .collect(),
        intensity: Some((0..n).map(|_| r.gen()).collect()),
        rgb: Some((0..n).map(|_| [r.gen(), r.gen(), r.gen()]).collect()),
    }
}

#[test]
fn ply_round_trip_all_encodings_with_segments_and_normals() {
    let cloud = sample_cloud(5000);
    let segment: Vec<i32> = (0..cloud.len() as i32).map(|i| i % 17 - 1).collect();
    let normals: Vec<Vector3<f32>> = (0..cloud.len())
        .map(|i| Vector3::new(0.0, (i as f32).sin(), (i as f32).cos()))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    for encoding in [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        let path = dir.path().join(format!("{encoding:?}.ply"));
        let opts = PlyWriteOptions {
            encoding,
            normals: Some(&normals),
            segment: Some(&segment),
            ..Default::default()
        };
        write_ply(&path, &cloud, &opts).unwrap();
        let (back, report, extra) = read_ply_with(&path, &["segment", "nz"]).unwrap();
        assert_eq!(report.points_loaded, cloud.len());
        assert_eq!(report.non_finite_dropped, 0);
        assert_eq!(
            back.points, cloud.points,
            "{encoding:?}: positions must survive exactly"
        );
        assert_eq!(back.intensity, cloud.intensity);
        assert_eq!(back.rgb, cloud.rgb);
        let seg_back: Vec<i32> = extra[0].iter().map(|&v| v as i32).collect();
        assert_eq!(seg_back, segment);
        for (a, b) in extra[1].iter().zip(&normals) {
            assert_eq!(*a as f32, b.z);
        }
    }
}

#[test]
fn ply_any_property_order_double_and_big_endian() {
    // Hand-built binary big-endian file: properties shuffled, doubles, ushort colours, a face
    // element before the vertices with list properties.
    let mut bytes = b"ply\r\nformat binary_big_endian 1.0\r\ncomment shuffled\r\nelement face 2\r\nproperty list uchar int vertex_indices\r\nelement vertex 2\r\nproperty ushort blue\r\nproperty double z\r\nproperty float scalar_Intensity\r\nproperty double x\r\nproperty ushort red\r\nproperty double y\r\nproperty ushort green\r\nend_header\r\n".to_vec();
    for face in [[0i32, 1, 0], [1, 0, 1]] {
        bytes.push(3);
        for i in face {
            bytes.extend_from_slice(&i.to_be_bytes());
        }
    }
    for (x, y, z, i, (r, g, b)) in [
        (1.5f64, -2.0f64, 3.25f64, 0.5f32, (65535u16, 0u16, 32896u16)),
        (600.125, 7.0, -1.0, 0.25, (0, 65535, 0)),
    ] {
        bytes.extend_from_slice(&b.to_be_bytes());
        bytes.extend_from_slice(&z.to_be_bytes());
        bytes.extend_from_slice(&i.to_be_bytes());
        bytes.extend_from_slice(&x.to_be_bytes());
        bytes.extend_from_slice(&r.to_be_bytes());
        bytes.extend_from_slice(&y.to_be_bytes());
        bytes.extend_from_slice(&g.to_be_bytes());
    }
    let (cloud, report, _) = parse_ply(&bytes, "hand.ply", &[]).unwrap();
    assert_eq!(report.points_loaded, 2);
    assert_eq!(
        cloud.points,
        vec![
            Point3::new(1.5, -2.0, 3.25),
            Point3::new(600.125, 7.0, -1.0)
        ]
    );
    assert_eq!(cloud.intensity, Some(vec![0.5, 0.25]));
    assert_eq!(cloud.rgb, Some(vec![[255, 0, 128], [0, 255, 0]]));
}

#[test]
fn ply_ascii_with_faces_after_vertices_and_nan_points_dropped_and_counted() {
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float y\nproperty float x\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1 2 3 10 20 30\nnan 0 0 1 1 1\n4 5 inf 1 1 1\n-1 -2 -3 40 50 60\n3 0 1 2\n";
    let (cloud, report, _) = parse_ply(text.as_bytes(), "ascii.ply", &[]).unwrap();
    assert_eq!(report.points_in_file, 4);
    assert_eq!(report.non_finite_dropped, 2);
    assert_eq!(
        cloud.points,
        vec![Point3::new(2.0, 1.0, 3.0), Point3::new(-2.0, -1.0, -3.0)]
    );
    assert_eq!(cloud.rgb, Some(vec![[10, 20, 30], [40, 50, 60]]));
    assert!(cloud.intensity.is_none());
}

#[test]
fn ply_malformed_inputs_give_clear_errors() {
    let cloud = sample_cloud(100);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.ply");
    write_ply(&path, &cloud, &PlyWriteOptions::default()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // Truncated binary body.
    let err = parse_ply(&bytes[..bytes.len() - 10], "trunc.ply", &[]).unwrap_err();
    assert!(
        matches!(
            err,
            CloudError::ShortData {
                expected: 100,
                found: 99,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("trunc.ply") && err.to_string().contains("100"),
        "{err}"
    );
    // Not a PLY at all.
    let err = parse_ply(b"hello world", "x.ply", &[]).unwrap_err();
    assert!(
        matches!(err, CloudError::BadHeader { .. }) && err.to_string().contains("ply"),
        "{err}"
    );
    // No end_header.
    let err = parse_ply(b"ply\nformat ascii 1.0\nelement vertex 1\n", "x.ply", &[]).unwrap_err();
    assert!(err.to_string().contains("end_header"), "{err}");
    // Unknown property type.
    let err = parse_ply(
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
        "x.ply",
        &[],
    )
    .unwrap_err();
    assert!(err.to_string().contains("float128"), "{err}");
    // Missing coordinate.
    let err = parse_ply(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n", "x.ply", &[]).unwrap_err();
    assert!(err.to_string().contains("`z`"), "{err}");
    // Ascii with a bad number and with too few lines.
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let err = parse_ply(
        format!("{head}1 2 3\n4 five 6\n7 8 9\n").as_bytes(),
        "x.ply",
        &[],
    )
    .unwrap_err();
    assert!(
        matches!(err, CloudError::BadData { record: 1, .. }) && err.to_string().contains("five"),
        "{err}"
    );
    let err = parse_ply(format!("{head}1 2 3\n4 5 6\n").as_bytes(), "x.ply", &[]).unwrap_err();
    assert!(
        matches!(
            err,
            CloudError::ShortData {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{err}"
    );
    // Missing file names the path.
    let err = read_ply(&dir.path().join("missing.ply")).unwrap_err();
    assert!(err.to_string().contains("missing.ply"), "{err}");
    // Unknown extension.
    assert!(matches!(
        read_cloud(dir.path().join("a.obj")),
        Err(CloudError::UnsupportedFormat(_))
    ));
}

#[test]
fn xyz_layouts_round_trip_and_errors() {
    let cloud = sample_cloud(300);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.xyz");
    write_xyz(&path, &cloud).unwrap();
    let (back, report) = read_cloud(&path).unwrap();
    assert_eq!(report.format, CloudFormat::Xyz);
    assert_eq!(back.points, cloud.points);
    assert_eq!(back.intensity, cloud.intensity);
    assert_eq!(back.rgb, cloud.rgb);
    // PTS with a count line, commas, a comment and a NaN.
    let (c, r) = parse_xyz(b"3\n# comment\n1,2,3\n4,5,6\nnan,1,1\n", "p.pts").unwrap();
    assert_eq!((c.len(), r.non_finite_dropped, r.points_in_file), (2, 1, 3));
    let err = parse_xyz(b"1 2 3\n4 5\n", "bad.xyz").unwrap_err();
    assert!(
        matches!(err, CloudError::BadData { record: 1, .. }),
        "{err}"
    );
    let err = parse_xyz(b"1 2\n", "bad.xyz").unwrap_err();
    assert!(matches!(err, CloudError::BadHeader { .. }), "{err}");
}

#[test]
fn real_ply_files_load_with_manifest_counts() {
    let dir = pointcloud_dir();
    // Counts from the data MANIFEST (finite points as read by Open3D).
    for (file, points, intensity, rgb) in [
        ("scan2bimws_sample1.ply", 76_738, true, true),
        ("scan2bimws_sample2.ply", 137_623, true, true),
        ("scan2bimws_sample3.ply", 138_093, true, true),
        ("scan2bimws_registration_1.ply", 86_650, false, true),
    ] {
        let (cloud, report) = read_cloud(dir.join(file)).unwrap();
        assert_eq!(cloud.len(), points, "{file}");
        assert_eq!(report.points_loaded, points);
        assert_eq!(cloud.intensity.is_some(), intensity, "{file} intensity");
        assert_eq!(cloud.rgb.is_some(), rgb, "{file} rgb");
        let b = cloud.bounds().unwrap();
        assert!(
            b.extent().iter().all(|e| *e > 1.0 && *e < 2000.0),
            "{file}: extent {:?}",
            b.extent()
        );
    }
    // The registration scan is georeferenced with z about 284-288 m (MANIFEST).
    let (cloud, _) = read_cloud(dir.join("scan2bimws_registration_1.ply")).unwrap();
    let b = cloud.bounds().unwrap();
    assert!(b.min.z > 280.0 && b.max.z < 295.0, "{b:?}");
}

#[test]
fn ply_element_size_and_count_arithmetic_is_checked() {
    // A face element before the vertices: 2^62 records of 8 bytes wrap to 0.
    let head = "ply\nformat binary_little_endian 1.0\nelement face 2305843009213693952\nproperty double a\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let mut bytes = head.as_bytes().to_vec();
    bytes.extend_from_slice(&[0; 12]);
    let err = parse_ply(&bytes, "wrap.ply", &[]).unwrap_err();
    assert!(err.to_string().contains("wrap.ply"), "{err}");
    // A list length of 2^32 - 1 items of 8 bytes, and a negative float length.
    for (count_ty, len) in [
        ("uint", u32::MAX.to_le_bytes().to_vec()),
        ("float", (-3f32).to_le_bytes().to_vec()),
    ] {
        let head = format!("ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list {count_ty} double v\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
        let mut bytes = head.into_bytes();
        bytes.extend_from_slice(&len);
        bytes.extend_from_slice(&[0; 12]);
        let err = parse_ply(&bytes, "list.ply", &[]).unwrap_err();
        assert!(err.to_string().contains("element `face`"), "{err}");
    }
    // A vertex count past the limit.
    let head = "ply\nformat ascii 1.0\nelement vertex 900000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
    let err = parse_ply(head.as_bytes(), "many.ply", &[]).unwrap_err();
    assert!(err.to_string().contains("max_points"), "{err}");
}
