//! One k-NN table for several stages: the `*_from_table` stages agree with the index-based
//! ones, and `KnnTable::retain` renumbers rows as `retain_mask` renumbers points.

use super::common::{noisy_plane, rng};
use crate::cloud::filters::{
    radius_outliers, radius_outliers_from_table, statistical_outliers,
    statistical_outliers_from_table, StatisticalParams,
};
use crate::cloud::normals::{estimate_normals, estimate_normals_from_table, NormalParams};
use crate::cloud::region_growing::{
    region_growing, region_growing_from_table, RegionGrowingParams,
};
use crate::cloud::{self_knn_table, KnnIndex, PointCloud};
use nalgebra::{Point3, Vector3};
use rand::Rng;

/// Two noisy planes at a right angle, a cylinder, some scattered outliers and exact duplicates.
pub(super) fn mixed_scene(seed: u64) -> Vec<Point3<f32>> {
    let mut r = rng(seed);
    let mut pts = noisy_plane(
        &mut r,
        12_000,
        Point3::origin(),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
        0.002,
    );
    pts.extend(noisy_plane(
        &mut r,
        6_000,
        Point3::origin(),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        0.002,
    ));
    for _ in 0..4_000 {
        let (t, a): (f32, f32) = (r.gen(), r.gen_range(0.0..std::f32::consts::TAU));
        pts.push(Point3::new(
            0.3 + 1.4 * t,
            1.0 + 0.1 * a.cos(),
            0.5 + 0.1 * a.sin(),
        ));
    }
    for _ in 0..150 {
        pts.push(Point3::new(
            r.gen_range(-1.0..3.0),
            r.gen_range(-1.0..3.0),
            r.gen_range(0.1..2.0),
        ));
    }
    for i in (0..pts.len()).step_by(997) {
        pts.push(pts[i]);
    }
    pts
}

#[test]
fn stages_from_one_table_match_the_index_based_stages() {
    let pts = mixed_scene(21);
    let index = KnnIndex::build(&pts).unwrap();
    let table = self_knn_table(&pts, 16).unwrap();
    assert_eq!((table.k, table.len()), (16, pts.len()));
    let want = index.self_table(16, None);
    assert_eq!(table.indices, want.indices);
    assert_eq!(table.sq_dists, want.sq_dists);

    let sp = StatisticalParams {
        k: 12,
        std_mul: 1.0,
    };
    let a = statistical_outliers(&pts, &index, &sp).unwrap();
    let b = statistical_outliers_from_table(&table, &sp).unwrap();
    assert_eq!(a, b);
    assert!(a.removed > 100, "{} removed", a.removed);
    let a = radius_outliers(&pts, &index, 0.03, 5).unwrap();
    let b = radius_outliers_from_table(&table, 0.03, 5).unwrap();
    assert_eq!(a, b);

    let np = NormalParams {
        k: 16,
        ..Default::default()
    };
    let na = estimate_normals(&pts, &index, &np).unwrap();
    let nb = estimate_normals_from_table(&pts, &table, &np).unwrap();
    // Same neighbours in the same order: bit-identical PCA.
    assert_eq!(format!("{na:?}"), format!("{nb:?}"));
    let np10 = NormalParams {
        k: 10,
        radius: Some(0.02),
        viewpoint: Some(Point3::new(1.0, 1.0, 3.0)),
    };
    let na = estimate_normals(&pts, &index, &np10).unwrap();
    let nb = estimate_normals_from_table(&pts, &table, &np10).unwrap();
    assert_eq!(format!("{na:?}"), format!("{nb:?}"));

    let rp = RegionGrowingParams {
        k: 12,
        theta_th_deg: 5.0,
        curvature_th: 0.05,
        min_size: 50,
        ..Default::default()
    };
    let normals = estimate_normals(&pts, &index, &np).unwrap();
    let sa = region_growing(&pts, &normals, &index, &rp).unwrap();
    let sb = region_growing_from_table(&pts, &normals, &table, &rp).unwrap();
    assert_eq!(sa, sb);
    assert!(sa.segments.len() >= 3, "{} segments", sa.segments.len());
}

#[test]
fn retained_table_is_the_filtered_clouds_table_except_next_to_removed_points() {
    let pts = mixed_scene(22);
    let table = self_knn_table(&pts, 16).unwrap();
    let sor = statistical_outliers_from_table(
        &table,
        &StatisticalParams {
            k: 12,
            std_mul: 1.0,
        },
    )
    .unwrap();
    let kept = table.retain(&sor.keep).unwrap();
    let mut cloud = PointCloud::from_points(pts.clone());
    cloud.retain_mask(&sor.keep).unwrap();
    assert_eq!((kept.k, kept.len()), (16, cloud.len()));
    let exact = self_knn_table(&cloud.points, 16).unwrap();
    let mut same = 0;
    for i in 0..cloud.len() {
        let row = kept.row(i);
        let valid = row.iter().take_while(|&&j| j != u32::MAX).count();
        // A shortened row is the exact row's prefix; padding only at the end.
        assert!(row[valid..].iter().all(|&j| j == u32::MAX));
        assert_eq!(row[..valid], exact.row(i)[..valid], "row {i}");
        for (&j, &d) in row[..valid].iter().zip(kept.row_sq_dists(i)) {
            assert_eq!(
                (cloud.points[j as usize] - cloud.points[i]).norm_squared(),
                d
            );
        }
        same += usize::from(valid == 16);
    }
    // Outliers are few and mostly far from the surface: almost every row is untouched.
    assert!(
        same * 100 >= cloud.len() * 98,
        "{same} of {} rows whole",
        cloud.len()
    );
    // Stages accept the retained table.
    let normals = estimate_normals_from_table(&cloud.points, &kept, &NormalParams::default());
    assert!(normals.unwrap().valid_count() > cloud.len() * 99 / 100);
}

#[test]
fn tables_of_the_wrong_shape_are_refused_by_name() {
    let pts = mixed_scene(23);
    let table = self_knn_table(&pts, 8).unwrap();
    let e = statistical_outliers_from_table(
        &table,
        &StatisticalParams {
            k: 12,
            std_mul: 1.0,
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("needs 13 neighbours"), "{e}");
    let e = estimate_normals_from_table(&pts[1..], &table, &NormalParams::default()).unwrap_err();
    assert!(e.to_string().contains("rows"), "{e}");
    assert!(table.retain(&[true; 3]).is_err());
    // Tiny and empty clouds: rows as long as the cloud allows.
    let small = self_knn_table(&pts[..3], 16).unwrap();
    assert_eq!(small.k, 3);
    assert!(statistical_outliers_from_table(&small, &StatisticalParams::default()).is_ok());
    assert!(self_knn_table(&[], 16).unwrap().is_empty());
}

#[test]
fn grid_table_equals_the_tree_table_on_awkward_clouds() {
    let mut r = rng(24);
    let mut clouds: Vec<(&str, Vec<Point3<f32>>)> = vec![("mixed", mixed_scene(24))];
    // Uneven density: a dense patch on a sparse plane, and far stray points.
    let mut uneven = noisy_plane(
        &mut r,
        3_000,
        Point3::origin(),
        Vector3::new(5.0, 0.0, 0.0),
        Vector3::new(0.0, 5.0, 0.0),
        0.001,
    );
    uneven.extend(noisy_plane(
        &mut r,
        8_000,
        Point3::new(1.0, 1.0, 0.0),
        Vector3::new(0.2, 0.0, 0.0),
        Vector3::new(0.0, 0.2, 0.0),
        0.001,
    ));
    uneven.push(Point3::new(40.0, -30.0, 12.0));
    uneven.push(Point3::new(-20.0, 3.0, 0.5));
    clouds.push(("uneven", uneven));
    // A lattice with many exact ties, far from the origin (large coordinates).
    let lattice: Vec<Point3<f32>> = (0..4_096)
        .map(|i| {
            Point3::new(
                1000.0 + (i % 16) as f32 * 0.02,
                -500.0 + (i / 16 % 16) as f32 * 0.02,
                30.0 + (i / 256) as f32 * 0.02,
            )
        })
        .collect();
    clouds.push(("lattice", lattice));
    // A line (one axis only) and a tiny cluster with coincident points.
    let line: Vec<Point3<f32>> = (0..2_000)
        .map(|i| Point3::new(i as f32 * 0.01, 0.5, 0.5))
        .collect();
    clouds.push(("line", line));
    let coincident = vec![Point3::new(1.0, 2.0, 3.0); 300];
    clouds.push(("coincident", coincident));
    for (name, pts) in &clouds {
        for k in [1, 7, 16, 24] {
            let want = KnnIndex::build(pts).unwrap().self_table(k, None);
            let got = self_knn_table(pts, k).unwrap();
            assert_eq!(got.k, want.k, "{name} k={k}");
            // Where the rows differ the tree has broken a tie at the k-th distance differently
            // (it fetches one extra neighbour by rotated distance): the grid's row must then be
            // the brute-force one, with the tree's distances.
            let mut differ = 0;
            for i in 0..pts.len() {
                if got.row(i) == want.row(i) && got.row_sq_dists(i) == want.row_sq_dists(i) {
                    continue;
                }
                differ += 1;
                let mut brute: Vec<(f32, u32)> = pts
                    .iter()
                    .enumerate()
                    .map(|(j, p)| ((p - pts[i]).norm_squared(), j as u32))
                    .collect();
                brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let (bd, bi): (Vec<f32>, Vec<u32>) = brute.into_iter().take(k).unzip();
                assert_eq!(
                    (got.row(i), got.row_sq_dists(i)),
                    (&bi[..], &bd[..]),
                    "{name} k={k} row {i}"
                );
                assert_eq!(
                    want.row_sq_dists(i),
                    &bd[..],
                    "{name} k={k} row {i}: tree distances"
                );
            }
            // Ties decide only on the lattice (and on coincident points, where the tree keeps
            // index order too).
            assert!(
                matches!(*name, "lattice" | "coincident") || differ * 100 <= pts.len(),
                "{name} k={k}: {differ} rows differ"
            );
        }
    }
    let e = self_knn_table(&[Point3::new(0.0, f32::NAN, 0.0)], 4).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
}

#[test]
fn exactly_retained_table_equals_the_filtered_clouds_table() {
    let pts = mixed_scene(25);
    let table = self_knn_table(&pts, 20).unwrap();
    // Drop one point in eight at random: many rows lose more than the 4 spare columns.
    let mut r = rng(26);
    let keep: Vec<bool> = (0..pts.len()).map(|_| r.gen::<f32>() > 0.125).collect();
    let sor = crate::cloud::filters::FilterMask {
        removed: keep.iter().filter(|k| !**k).count(),
        keep,
    };
    let mut cloud = PointCloud::from_points(pts.clone());
    cloud.retain_mask(&sor.keep).unwrap();
    let plain = table.retain(&sor.keep).unwrap();
    let exact_rows = table.retain_exact(&sor.keep, &cloud.points, 16).unwrap();
    let want = KnnIndex::build(&cloud.points).unwrap().self_table(16, None);
    let short = (0..cloud.len())
        .filter(|&i| plain.row(i)[15] == u32::MAX)
        .count();
    assert!(short > 0, "the test should have rows the filter shortened");
    for i in 0..cloud.len() {
        assert_eq!(exact_rows.row(i)[..16], *want.row(i), "row {i}");
        assert_eq!(
            exact_rows.row_sq_dists(i)[..16],
            *want.row_sq_dists(i),
            "row {i}"
        );
    }
    assert!(table
        .retain_exact(&sor.keep, &cloud.points[1..], 16)
        .is_err());
}
