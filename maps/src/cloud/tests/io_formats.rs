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

// ---- Hostile headers (issue #16): each is a clear error naming the field, never a panic
// and never an allocation the file's size does not back.

fn las_file(minor: u8, ext: &str, points: usize) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("seed.{ext}"));
    let mut builder = las::Builder::from((1, minor));
    builder.point_format = las::point::Format::new(if minor >= 4 { 6 } else { 0 }).unwrap();
    let header = builder.into_header().unwrap();
    let mut w = las::Writer::from_path(&path, header).unwrap();
    for i in 0..points {
        w.write_point(las::Point {
            x: i as f64,
            y: 2.0,
            z: 3.0,
            gps_time: (minor >= 4).then_some(1.0),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
    std::fs::read(&path).unwrap()
}

fn read_las_bytes(bytes: &[u8], ext: &str) -> CloudError {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("hostile.{ext}"));
    std::fs::write(&path, bytes).unwrap();
    let err = read_cloud(&path).expect_err("hostile LAS must be refused");
    assert!(
        err.to_string().contains("hostile."),
        "names the file: {err}"
    );
    err
}

#[test]
fn pcd_huge_count_is_a_header_error_not_a_panic() {
    // 4 x 2^62 wraps to 0 in u64: the record offsets used to wrap and a slice index panicked.
    for count in ["4611686018427387904", "18446744073709551615", "4294967296"] {
        let text = format!(
            "VERSION 0.7\nFIELDS x y z pad\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 {count}\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n0123456789ab0123"
        );
        let err = parse_pcd(text.as_bytes(), "count.pcd").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("count.pcd"), "{msg}");
        assert!(
            msg.contains("COUNT") || msg.contains("short"),
            "count {count}: {msg}"
        );
    }
    let err = parse_pcd(
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 0 1 1\nPOINTS 1\nDATA binary\n0123456789ab",
        "zero.pcd",
    )
    .unwrap_err();
    assert!(err.to_string().contains("COUNT 0"), "{err}");
}

#[test]
fn pcd_width_times_height_overflow_is_a_header_error() {
    let err = parse_pcd(
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4294967296\nHEIGHT 4294967297\nDATA ascii\n1 2 3\n",
        "wh.pcd",
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("WIDTH 4294967296 x HEIGHT 4294967297"),
        "{err}"
    );
    // Past the point limit (not overflowing): refused before anything is read.
    let err = parse_pcd(
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000\nHEIGHT 100000\nDATA ascii\n1 2 3\n",
        "big.pcd",
    )
    .unwrap_err();
    assert!(err.to_string().contains("max_points"), "{err}");
}

#[test]
fn pcd_compressed_size_beyond_lzf_expansion_reserves_nothing() {
    // 357,913,941 points x 12 bytes = 4,294,967,292 bytes announced from 4 compressed bytes:
    // LZF cannot expand that much, so nothing is reserved.
    let mut bytes =
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 357913941\nDATA binary_compressed\n"
            .to_vec();
    bytes.extend_from_slice(&4u32.to_le_bytes());
    bytes.extend_from_slice(&4_294_967_292u32.to_le_bytes());
    bytes.extend_from_slice(&[0, 1, 2, 3]);
    let err = parse_pcd(&bytes, "bomb.pcd").unwrap_err();
    assert!(err.to_string().contains("LZF expands at most"), "{err}");
    // A smaller limit refuses it from the header alone.
    let limits = crate::cloud::io::ReadLimits { max_points: 1000 };
    let err =
        crate::cloud::io::pcd::parse_pcd_with_limits(&bytes, "bomb.pcd", &limits).unwrap_err();
    assert!(err.to_string().contains("limit of 1000"), "{err}");
}

#[test]
fn las_14_header_claiming_2_62_points_is_refused() {
    for ext in ["las", "laz"] {
        let mut bytes = las_file(4, ext, 10);
        bytes[107..111].copy_from_slice(&0u32.to_le_bytes());
        bytes[247..255].copy_from_slice(&(1u64 << 62).to_le_bytes());
        let err = read_las_bytes(&bytes, ext);
        assert!(
            err.to_string().contains("number_of_point_records")
                && err.to_string().contains("4611686018427387904"),
            "{ext}: {err}"
        );
    }
}

#[test]
fn las_header_offsets_and_counts_beyond_the_file_are_refused() {
    let good = las_file(4, "las", 10);
    assert!(read_cloud_bytes_ok(&good));
    let len = good.len() as u64;
    let cases: [(usize, Vec<u8>, &str); 6] = [
        (94, 60000u16.to_le_bytes().to_vec(), "header_size"),
        (
            96,
            (len as u32 + 1).to_le_bytes().to_vec(),
            "offset_to_point_data",
        ),
        (
            100,
            u32::MAX.to_le_bytes().to_vec(),
            "number_of_variable_length_records",
        ),
        (105, 1u16.to_le_bytes().to_vec(), "point_data_record_length"),
        (107, 11u32.to_le_bytes().to_vec(), "number_of_point_records"),
        (
            243,
            5u32.to_le_bytes().to_vec(),
            "extended_variable_length_record",
        ),
    ];
    for (at, value, field) in cases {
        let mut bad = good.clone();
        bad[at..at + value.len()].copy_from_slice(&value);
        if field.starts_with("extended") {
            bad[235..243].copy_from_slice(&(len - 10).to_le_bytes());
        }
        let err = read_las_bytes(&bad, "las");
        assert!(err.to_string().contains(field), "{field}: {err}");
    }
}

fn read_cloud_bytes_ok(bytes: &[u8]) -> bool {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ok.las");
    std::fs::write(&path, bytes).unwrap();
    read_cloud(&path).is_ok()
}

#[test]
fn e57_record_count_beyond_the_file_is_refused_without_reserving_it() {
    let seed = std::fs::read(pointcloud_dir().join("e57crate_tiny_spherical.e57")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("count.e57");
    // Same-length edits keep the XML section's offsets: squeeze indentation to make room.
    let edit = |count: &str| {
        crate::cloud::io::e57::edit_xml(&seed, |xml| {
            xml.replace("recordCount=\"360\"", &format!("recordCount=\"{count}\""))
                .replace("          ", "  ")
        })
        .unwrap()
    };
    // Unchanged count: the edit itself keeps the file valid.
    std::fs::write(&path, edit("360")).unwrap();
    assert_eq!(read_cloud(&path).unwrap().1.points_in_file, 180);
    for count in ["4611686018427387904", "600000000", "361"] {
        std::fs::write(&path, edit(count)).unwrap();
        let err = read_cloud(&path).expect_err(count);
        assert!(err.to_string().contains("count.e57"), "{count}: {err}");
    }
    std::fs::write(&path, edit("600000000")).unwrap();
    let err = read_cloud(&path).unwrap_err();
    assert!(err.to_string().contains("recordCount"), "{err}");
}

#[test]
fn lzf_announced_length_is_checked_before_reserving() {
    // 4 GiB announced from one literal byte: refused at once.
    crate::cloud::io::fuzz_lzf(&[0xff, 0xff, 0xff, 0xff, 0x00, 0x41]);
    crate::cloud::io::fuzz_lzf(&[0x01, 0x00, 0x00, 0x00, 0x00, 0x41]);
}

/// `maps/fuzz/<dir>/<target>/*`: the fuzz seeds and every crash the fuzzers found.
fn fuzz_files(dir: &str) -> Vec<(String, std::path::PathBuf)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz")
        .join(dir);
    let mut out = Vec::new();
    for target in std::fs::read_dir(&root).into_iter().flatten().flatten() {
        for f in std::fs::read_dir(target.path())
            .into_iter()
            .flatten()
            .flatten()
        {
            out.push((target.file_name().to_string_lossy().into_owned(), f.path()));
        }
    }
    out.sort();
    out
}

fn fuzz_body(target: &str, bytes: &[u8]) {
    use crate::cloud::io::{fuzz_cloud, fuzz_lzf};
    match target {
        "ply" => fuzz_cloud(CloudFormat::Ply, bytes),
        "pcd" => fuzz_cloud(CloudFormat::Pcd, bytes),
        "xyz" => fuzz_cloud(CloudFormat::Xyz, bytes),
        "las" => fuzz_cloud(CloudFormat::Las, bytes),
        "e57" => {
            let mut b = bytes.to_vec();
            crate::cloud::io::e57::fix_page_crcs(&mut b);
            fuzz_cloud(CloudFormat::E57, &b)
        }
        "lzf" => fuzz_lzf(bytes),
        "nav2" => crate::grid::nav2::fuzz_map(bytes),
        other => panic!("unknown fuzz target folder {other}"),
    }
}

/// Every input the fuzzers found crashing (kept in `maps/fuzz/regressions/<target>/`) and every
/// seed runs through the target's body without a panic.
#[test]
fn fuzz_regressions_and_seeds_never_panic() {
    let files: Vec<_> = fuzz_files("regressions")
        .into_iter()
        .chain(fuzz_files("seeds"))
        .collect();
    assert!(files.len() >= 7, "seeds missing: {files:?}");
    for (target, path) in files {
        let bytes = std::fs::read(&path).unwrap();
        let r = std::panic::catch_unwind(|| fuzz_body(&target, &bytes));
        assert!(r.is_ok(), "{target}: {} panics", path.display());
    }
}

/// Writes the seeds of the formats the shared data has no sample of (`cargo test -p
/// bimscan-maps -- --ignored write_fuzz_seeds`); they are committed under `maps/fuzz/seeds`.
#[test]
#[ignore]
fn write_fuzz_seeds() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let put = |target: &str, name: &str, bytes: &[u8]| {
        std::fs::create_dir_all(root.join(target)).unwrap();
        std::fs::write(root.join(target).join(name), bytes).unwrap();
    };
    put("las", "v12.las", &las_file(2, "las", 20));
    put("las", "v14.las", &las_file(4, "las", 20));
    put("las", "v12.laz", &las_file(2, "laz", 20));
    put("las", "v14.laz", &las_file(4, "laz", 20));
    put(
        "xyz",
        "xyz_i_rgb.xyz",
        b"12\n# pts\n1 2 3 0.5 10 20 30\n4.5,5,6,0.25,1,2,3\n7;8;9;1;255;0;0\n",
    );
    put("xyz", "xyz.xyz", b"1 2 3\n4 5 6\n");
    let pgm: &[u8] = b"P5\n# bimscan map\n3 2\n255\n\x00\xfe\xcd\xfe\x00\xcd";
    let yaml = b"image: m.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    put("nav2", "trinary_p5", &[&yaml[..], b"\0", pgm].concat());
    let ascii: &[u8] = b"P2\n3 2\n100\n0 100 50\n100 0 50\n";
    let scale = b"image: m.pgm\nmode: scale\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\n";
    put("nav2", "scale_p2", &[&scale[..], b"\0", ascii].concat());
    let raw: Vec<u8> = (0..64u8).map(|i| i.wrapping_mul(37)).collect();
    let packed = crate::cloud::io::lzf_compress_for_tests(&raw);
    put(
        "lzf",
        "ramp",
        &[&(raw.len() as u32).to_le_bytes()[..], &packed].concat(),
    );
}
