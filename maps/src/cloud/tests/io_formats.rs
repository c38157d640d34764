//! PCD, E57, LAS/LAZ: real files from the shared data, round trips, broken input.

use super::common::{pointcloud_dir, rng};
use crate::cloud::io::pcd::{parse_pcd, write_pcd, PcdEncoding};
use crate::cloud::io::{read_cloud, CloudFormat};
use crate::cloud::normals::{estimate_normals, NormalParams};
use crate::cloud::plane::{fit_plane_robust, RobustPlaneParams};
use crate::cloud::region_growing::{region_growing, RegionGrowingParams};
use crate::cloud::{CloudError, KnnIndex, PointCloud};
use nalgebra::Point3;
use rand::Rng;

#[test]
fn real_pcd_files_load_with_manifest_counts() {
    let dir = pointcloud_dir();
    for (file, finite, rgb) in [
        ("pcldata_room_scan1.pcd", 112_586, false),
        ("pcldata_room_scan2.pcd", 112_624, false),
        ("pcldata_region_growing_tutorial.pcd", 108_104, true),
        ("pcldata_lamppost.pcd", 1_771, false),
        ("pcldata_table_scene_mug_stereo_textured.pcd", 209_280, true),
    ] {
        let (cloud, report) = read_cloud(dir.join(file)).unwrap();
        assert_eq!(report.format, CloudFormat::Pcd);
        assert_eq!(cloud.len(), finite, "{file}");
        assert_eq!(cloud.rgb.is_some(), rgb, "{file}");
        assert!(cloud.bounds().unwrap().extent().max() > 0.5, "{file}");
    }
    // The organised stereo cloud is 640 x 480 with NaN padding: dropped AND counted.
    let (_, report) = read_cloud(dir.join("pcldata_table_scene_mug_stereo_textured.pcd")).unwrap();
    assert_eq!(
        (report.points_in_file, report.non_finite_dropped),
        (307_200, 307_200 - 209_280)
    );
    // The lamp post is 5.9 m tall (MANIFEST).
    let (lamp, _) = read_cloud(dir.join("pcldata_lamppost.pcd")).unwrap();
    let h = lamp.bounds().unwrap().extent().z;
    assert!((h - 5.9).abs() < 0.3, "lamp post height {h}");
}

#[test]
fn pcl_region_growing_tutorial_cloud_segments_into_planar_regions() {
    // PCL's own RegionGrowing tutorial input (units mm) with the tutorial's parameters:
    // 50 neighbours for normals, 30 for growth, 3° smoothness, curvature 1.0, min 50 points.
    let (cloud, _) =
        read_cloud(pointcloud_dir().join("pcldata_region_growing_tutorial.pcd")).unwrap();
    let index = KnnIndex::build(&cloud.points).unwrap();
    let normals = estimate_normals(
        &cloud.points,
        &index,
        &NormalParams {
            k: 50,
            ..Default::default()
        },
    )
    .unwrap();
    let params = RegionGrowingParams {
        k: 30,
        theta_th_deg: 3.0,
        curvature_th: 1.0,
        min_size: 50,
        max_size: 1_000_000,
        ..Default::default()
    };
    let seg = region_growing(&cloud.points, &normals, &index, &params).unwrap();
    let covered: usize = seg.segments.iter().map(Vec::len).sum();
    assert!(seg.segments.len() >= 10, "{} segments", seg.segments.len());
    assert!(
        covered as f32 > 0.5 * cloud.len() as f32,
        "{covered} of {} points segmented",
        cloud.len()
    );
    // Smooth mode follows gently curved surfaces, so not every region is planar, but the
    // large beam faces are: at least one big region fits a plane to a few millimetres.
    let planar = seg
        .segments
        .iter()
        .filter(|s| s.len() > 2000)
        .filter(|s| {
            let pts: Vec<Point3<f32>> = s.iter().map(|&i| cloud.points[i as usize]).collect();
            let fit = fit_plane_robust(
                &pts,
                &RobustPlaneParams {
                    min_threshold: 0.5,
                    ..Default::default()
                },
            )
            .unwrap();
            fit.rms < 5.0 && fit.eigenvalues[2].sqrt() > 100.0
        })
        .count();
    assert!(planar >= 1, "no large planar region");
}

#[test]
fn pcd_round_trip_every_encoding_and_errors() {
    let mut r = rng(17);
    let n = 20_000;
    let cloud = PointCloud {
        // Quantised coordinates so LZF finds repeats, as in real scans.
        points: (0..n)
            .map(|i| {
                Point3::new(
                    (i % 100) as f32 * 0.01,
                    (i / 100) as f32 * 0.01,
                    r.gen_range(0.0..0.1),
                )
            })
            .collect(),
        intensity: Some((0..n).map(|_| r.gen()).collect()),
        rgb: Some((0..n).map(|i| [(i % 256) as u8, 7, r.gen()]).collect()),
    };
    let dir = tempfile::tempdir().unwrap();
    for enc in [
        PcdEncoding::Ascii,
        PcdEncoding::Binary,
        PcdEncoding::BinaryCompressed,
    ] {
        let path = dir.path().join(format!("{enc:?}.pcd"));
        write_pcd(&path, &cloud, enc).unwrap();
        let (back, report) = read_cloud(&path).unwrap();
        assert_eq!(report.points_loaded, n);
        assert_eq!(back, cloud, "{enc:?}");
        if enc == PcdEncoding::BinaryCompressed {
            let raw = n * 5 * 4;
            assert!(
                (std::fs::metadata(&path).unwrap().len() as usize) < raw,
                "LZF must compress"
            );
            // Truncated and corrupted compressed bodies are errors, not panics.
            let bytes = std::fs::read(&path).unwrap();
            let err = parse_pcd(&bytes[..bytes.len() - 100], "t.pcd").unwrap_err();
            assert!(err.to_string().contains("runs past the end"), "{err}");
            let mut bad = bytes.clone();
            let body = bytes
                .windows(23)
                .position(|w| w == b"DATA binary_compressed\n")
                .unwrap()
                + 23;
            for b in &mut bad[body + 8..body + 64] {
                *b = 0xff;
            }
            assert!(parse_pcd(&bad, "c.pcd").is_err());
        }
    }
    let head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n";
    let err = parse_pcd(format!("{head}1 2 3\n4 5 6\n").as_bytes(), "s.pcd").unwrap_err();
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
    let (c, r) = parse_pcd(
        format!("{head}1 2 3\nnan nan nan\n4 5 6\n").as_bytes(),
        "n.pcd",
    )
    .unwrap();
    assert_eq!((c.len(), r.non_finite_dropped), (2, 1));
    let err = parse_pcd(
        b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n0 0 0\n",
        "h.pcd",
    )
    .unwrap_err();
    assert!(
        matches!(err, CloudError::BadHeader { .. }) && err.to_string().contains("SIZE 2"),
        "{err}"
    );
    let err = parse_pcd(
        b"VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA binary\n",
        "h.pcd",
    )
    .unwrap_err();
    assert!(err.to_string().contains("`x`"), "{err}");
    let err = parse_pcd(b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA binary\n0123456789ab", "b.pcd").unwrap_err();
    assert!(
        matches!(
            err,
            CloudError::ShortData {
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn real_e57_files_load_all_scans_cartesian_spherical_and_scaled_integer() {
    let dir = pointcloud_dir();
    // pumpA: 155,201 finite points, float64 cartesian, intensity and colour (MANIFEST).
    let (pump, report) = read_cloud(dir.join("pye57_pumpAVisualReferenceImage.e57")).unwrap();
    assert_eq!(report.format, CloudFormat::E57);
    assert_eq!(pump.len(), 155_201);
    assert!(pump.intensity.is_some() && pump.rgb.is_some());
    let i = pump.intensity.as_ref().unwrap();
    assert!(i.iter().all(|v| (0.0..=1.0).contains(v)));
    let e = pump.bounds().unwrap().extent();
    assert!(
        e.x > 3.0 && e.x < 8.0 && e.z > 2.0 && e.z < 6.0,
        "pump skid extent {e:?}"
    );
    // Scaled-integer bunny.
    let (bunny, _) = read_cloud(dir.join("e57crate_bunnyInt19.e57")).unwrap();
    assert_eq!(bunny.len(), 30_571);
    // Spherical grid with invalid states: 180 of 360 valid, converted to cartesian.
    let (sph, r) = read_cloud(dir.join("e57crate_tiny_spherical.e57")).unwrap();
    assert_eq!(sph.len(), 180);
    assert_eq!(r.invalid_flagged, 180);
    assert!(sph.points.iter().all(|p| p.coords.norm() > 0.0));
    let (two, r) = read_cloud(dir.join("pye57_testWithNormals.e57")).unwrap();
    assert_eq!((two.len(), r.scans), (2, 1));
    // A file that is not E57 gives a clear error naming it.
    let tmp = tempfile::tempdir().unwrap();
    let fake = tmp.path().join("fake.e57");
    std::fs::write(
        &fake,
        b"this is not an e57 file at all, just text padding to some length",
    )
    .unwrap();
    let err = read_cloud(&fake).unwrap_err();
    assert!(err.to_string().contains("fake.e57"), "{err}");
}

#[test]
fn las_and_laz_round_trip_through_the_las_crate() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["las", "laz"] {
        let path = dir.path().join(format!("c.{ext}"));
        let mut builder = las::Builder::from((1, 2));
        builder.point_format = las::point::Format::new(2).unwrap();
        builder.transforms = las::Vector {
            x: las::Transform {
                scale: 0.001,
                offset: 500_000.0,
            },
            y: las::Transform {
                scale: 0.001,
                offset: 5_000_000.0,
            },
            z: las::Transform {
                scale: 0.001,
                offset: 0.0,
            },
        };
        let header = builder.into_header().unwrap();
        let mut w = las::Writer::from_path(&path, header).unwrap();
        for i in 0..1000 {
            let p = las::Point {
                x: 500_123.0 + i as f64 * 0.01,
                y: 5_000_456.0 + (i % 10) as f64,
                z: 12.5,
                intensity: 65535,
                color: Some(las::Color {
                    red: 65535,
                    green: 0,
                    blue: 32768,
                }),
                ..Default::default()
            };
            w.write_point(p).unwrap();
        }
        w.close().unwrap();
        let (cloud, report) = read_cloud(&path).unwrap();
        assert_eq!(
            (cloud.len(), report.format),
            (1000, CloudFormat::Las),
            "{ext}"
        );
        // UTM-size coordinates come back shifted, millimetres intact.
        assert_eq!(report.origin_shift, [500_000.0, 5_000_000.0, 0.0]);
        let p = cloud.points[10];
        assert!(
            (p.x as f64 - 123.1).abs() < 1e-4 && (p.y as f64 - 456.0).abs() < 1e-4 && p.z == 12.5,
            "{p:?}"
        );
        assert_eq!(cloud.rgb.as_ref().unwrap()[0], [255, 0, 128]);
        assert_eq!(cloud.intensity.as_ref().unwrap()[0], 1.0);
    }
}
