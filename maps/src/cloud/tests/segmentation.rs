//! Region growing, plane fits, voxel LoD, tiling and filters on known-answer scenes.

use super::common::{noisy_plane, rng};
use crate::cloud::filters::{crop_box, radius_outliers, statistical_outliers, StatisticalParams};
use crate::cloud::normals::{estimate_normals, NormalParams};
use crate::cloud::plane::{fit_plane, fit_plane_robust, RobustPlaneParams};
use crate::cloud::region_growing::{region_growing, RegionGrowingParams, UNSEGMENTED};
use crate::cloud::tiles::{tile_cloud, TileParams, TileSize};
use crate::cloud::voxel::{count_voxels, voxel_downsample, VoxelParams};
use crate::cloud::{Aabb, KnnIndex, PointCloud};
use nalgebra::{Point3, Vector3};
use rand::Rng;

fn segment(
    points: &[Point3<f32>],
    params: &RegionGrowingParams,
) -> crate::cloud::region_growing::Segmentation {
    let index = KnnIndex::build(points).unwrap();
    let normals = estimate_normals(
        points,
        &index,
        &NormalParams {
            k: 16,
            ..Default::default()
        },
    )
    .unwrap();
    region_growing(points, &normals, &index, params).unwrap()
}

#[test]
fn two_planes_at_a_right_angle_split_into_two_regions() {
    let mut r = rng(21);
    // Floor and wall meeting along the x axis, 1 mm noise.
    let mut pts = noisy_plane(
        &mut r,
        20_000,
        Point3::origin(),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
        0.001,
    );
    pts.extend(noisy_plane(
        &mut r,
        20_000,
        Point3::origin(),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, 2.0),
        0.001,
    ));
    let seg = segment(
        &pts,
        &RegionGrowingParams {
            theta_th_deg: 5.0,
            curvature_th: 0.02,
            min_size: 200,
            ..Default::default()
        },
    );
    assert_eq!(
        seg.segments.len(),
        2,
        "sizes {:?}",
        seg.segments.iter().map(Vec::len).collect::<Vec<_>>()
    );
    // Each region is one plane: >= 97 % of its points from the same half, and it holds most of that plane.
    for s in &seg.segments {
        let floor = s.iter().filter(|&&i| (i as usize) < 20_000).count();
        let purity = floor.max(s.len() - floor) as f32 / s.len() as f32;
        assert!(purity > 0.99, "purity {purity}");
        assert!(s.len() > 17_000, "region of {} points", s.len());
    }
    assert_eq!(seg.labels.len(), pts.len());
    let unsegmented = seg.labels.iter().filter(|&&l| l == UNSEGMENTED).count();
    assert!(unsegmented < 4000, "{unsegmented}");
    // Plane fits of each region recover the two planes.
    for s in &seg.segments {
        let sub: Vec<Point3<f32>> = s.iter().map(|&i| pts[i as usize]).collect();
        let fit = fit_plane_robust(&sub, &RobustPlaneParams::default()).unwrap();
        let n = fit.plane.normal;
        let axis = if n.z.abs() > 0.9 {
            Vector3::z()
        } else {
            Vector3::y()
        };
        assert!(n.dot(&axis).abs() > 0.9999, "{n:?}");
        assert!(fit.plane.d.abs() < 0.001 && fit.rms < 0.0015, "{fit:?}");
    }
}

/// Two planes joined by a quarter-cylinder fillet of radius 2 cm: adjacent normals differ by
/// less than θ everywhere, so only the curvature test can keep the planes apart.
fn filleted_corner() -> Vec<Point3<f32>> {
    let mut r = rng(8);
    let rad = 0.02f32;
    let mut pts = noisy_plane(
        &mut r,
        30_000,
        Point3::new(0.0, 0.0, rad),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        0.0,
    );
    for p in &mut pts {
        p.z = 0.0;
        p.y += rad;
    }
    let wall = noisy_plane(
        &mut r,
        30_000,
        Point3::new(0.0, 0.0, rad),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        0.0,
    );
    pts.extend(wall);
    // Fillet: centre line at y = rad, z = rad; angle from -90° (floor) to 180° (wall at y = 0).
    for _ in 0..4000 {
        let x: f32 = r.gen();
        let a = r.gen_range(std::f32::consts::PI..1.5 * std::f32::consts::PI);
        pts.push(Point3::new(x, rad + rad * a.cos(), rad + rad * a.sin()));
    }
    pts
}

#[test]
fn curvature_threshold_stops_growth_across_a_fillet() {
    let pts = filleted_corner();
    let base = RegionGrowingParams {
        theta_th_deg: 15.0,
        min_size: 500,
        ..Default::default()
    };
    // Without a working curvature test the smooth fillet glues both planes into one region.
    let glued = segment(
        &pts,
        &RegionGrowingParams {
            curvature_th: f32::INFINITY,
            ..base
        },
    );
    assert_eq!(
        glued.segments.len(),
        1,
        "{:?}",
        glued.segments.iter().map(Vec::len).collect::<Vec<_>>()
    );
    assert!(glued.segments[0].len() > 60_000);
    // With it, fillet points join but do not seed, and the planes stay apart.
    let split = segment(
        &pts,
        &RegionGrowingParams {
            curvature_th: 0.001,
            ..base
        },
    );
    let big: Vec<usize> = split
        .segments
        .iter()
        .map(Vec::len)
        .filter(|&l| l > 20_000)
        .collect();
    assert_eq!(
        big.len(),
        2,
        "{:?}",
        split.segments.iter().map(Vec::len).collect::<Vec<_>>()
    );
    for s in split.segments.iter().filter(|s| s.len() > 20_000) {
        let floor = s.iter().filter(|&&i| i < 30_000).count();
        let wall = s.iter().filter(|&&i| (30_000..60_000).contains(&i)).count();
        assert!(
            floor.min(wall) < 100,
            "region mixes floor {floor} and wall {wall}"
        );
    }
}

#[test]
fn region_growing_rejects_absurd_parameters() {
    let pts = vec![Point3::origin(); 10];
    let index = KnnIndex::build(&pts).unwrap();
    let normals = estimate_normals(&pts, &index, &NormalParams::default()).unwrap();
    for bad in [
        RegionGrowingParams {
            theta_th_deg: 0.0,
            ..Default::default()
        },
        RegionGrowingParams {
            theta_th_deg: 200.0,
            ..Default::default()
        },
        RegionGrowingParams {
            curvature_th: f32::NAN,
            ..Default::default()
        },
        RegionGrowingParams {
            k: 1,
            ..Default::default()
        },
        RegionGrowingParams {
            min_size: 10,
            max_size: 5,
            ..Default::default()
        },
    ] {
        assert!(
            region_growing(&pts, &normals, &index, &bad).is_err(),
            "{bad:?}"
        );
    }
    // Coincident points: every normal is NaN, nothing is segmented, no panic.
    let seg = region_growing(
        &pts,
        &normals,
        &index,
        &RegionGrowingParams {
            min_size: 1,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(seg.segments.is_empty() && seg.labels.iter().all(|&l| l == UNSEGMENTED));
}

#[test]
fn robust_plane_refit_ignores_outliers() {
    let mut r = rng(4);
    let mut pts = noisy_plane(
        &mut r,
        5000,
        Point3::new(0.0, 0.0, 1.0),
        Vector3::new(3.0, 0.0, 0.3),
        Vector3::new(0.0, 3.0, 0.0),
        0.002,
    );
    // 20 % clutter 5-50 cm in front of the plane.
    for _ in 0..1000 {
        let x = r.gen_range(0.0..3.0);
        pts.push(Point3::new(
            x,
            r.gen_range(0.0..3.0),
            1.0 + 0.1 * x + r.gen_range(0.05..0.5),
        ));
    }
    let truth = Vector3::new(3.0f64, 0.0, 0.3)
        .cross(&Vector3::new(0.0, 3.0, 0.0))
        .normalize();
    let naive = fit_plane(&pts).unwrap();
    let robust = fit_plane_robust(&pts, &RobustPlaneParams::default()).unwrap();
    let angle = |n: Vector3<f64>| n.dot(&truth).abs().acos().to_degrees();
    assert!(
        angle(robust.plane.normal) < 0.2,
        "{}",
        angle(robust.plane.normal)
    );
    assert!((robust.rms - 0.002).abs() < 0.0005, "rms {}", robust.rms);
    assert!(robust
        .inliers
        .iter()
        .all(|&i| i < 5000 || pts[i as usize].z < 1.06 + 0.1 * pts[i as usize].x));
    assert!(robust.inliers.iter().filter(|&&i| i >= 5000).count() < 20);
    assert!(naive.rms > 3.0 * robust.rms);
    assert!(fit_plane(&pts[..2]).is_err());
}

#[test]
fn voxel_counts_exact_on_a_lattice() {
    // 40 x 30 x 10 lattice at 1 cm, offset half a step: 2 cm voxels hold exactly 2x2x2 points.
    let h = 0.01f32;
    let mut pts = Vec::new();
    for z in 0..10 {
        for y in 0..30 {
            for x in 0..40 {
                pts.push(Point3::new(
                    (x as f32 + 0.5) * h,
                    (y as f32 + 0.5) * h,
                    (z as f32 + 0.5) * h,
                ));
            }
        }
    }
    let mut cloud = PointCloud::from_points(pts);
    cloud.intensity = Some((0..cloud.len()).map(|i| (i % 2) as f32).collect());
    let out = voxel_downsample(
        &cloud,
        &VoxelParams {
            size: Some(0.02),
            point_count: None,
        },
    )
    .unwrap();
    assert_eq!(out.cloud.len(), 20 * 15 * 5);
    assert_eq!(count_voxels(&cloud.points, 0.02).unwrap(), 1500);
    // Centroids sit at voxel centres (lattice-symmetric), intensity averages to 0.5.
    for p in &out.cloud.points {
        let f = (p.coords / 0.02).map(|v| (v - v.floor() - 0.5).abs());
        assert!(f.max() < 1e-3, "{p:?}");
    }
    assert!(out
        .cloud
        .intensity
        .unwrap()
        .iter()
        .all(|&i| (i - 0.5).abs() < 1e-6));
    // A target count gives at most that many points and near it.
    let out = voxel_downsample(
        &cloud,
        &VoxelParams {
            size: None,
            point_count: Some(1000),
        },
    )
    .unwrap();
    assert!(
        out.cloud.len() <= 1000 && out.cloud.len() > 300,
        "{} points at {}",
        out.cloud.len(),
        out.size
    );
    let out = voxel_downsample(
        &cloud,
        &VoxelParams {
            size: Some(0.011),
            point_count: Some(500),
        },
    )
    .unwrap();
    assert!(out.cloud.len() <= 500 && out.size >= 0.011);
    assert!(voxel_downsample(
        &cloud,
        &VoxelParams {
            size: Some(0.0),
            point_count: None
        }
    )
    .is_err());
    assert!(voxel_downsample(
        &cloud,
        &VoxelParams {
            size: Some(1e-9),
            point_count: None
        }
    )
    .is_err());
    assert!(voxel_downsample(&cloud, &VoxelParams::default()).is_err());
}

#[test]
fn tiles_cover_every_point_once_as_owner_and_share_the_margin() {
    let mut r = rng(9);
    let pts: Vec<Point3<f32>> = (0..50_000)
        .map(|_| {
            Point3::new(
                r.gen_range(0.0..10.0),
                r.gen_range(0.0..6.0),
                r.gen_range(0.0..3.0),
            )
        })
        .collect();
    let tiles = tile_cloud(
        &pts,
        &TileParams {
            size: TileSize::Metres([4.0, 4.0, 4.0]),
            overlap: 0.25,
        },
    )
    .unwrap();
    assert_eq!(tiles.len(), 3 * 2);
    let mut owners = vec![0u32; pts.len()];
    let mut seen = vec![0u32; pts.len()];
    for t in &tiles {
        for &i in &t.indices {
            let p = &pts[i as usize];
            assert!(t.extended.contains(p));
            seen[i as usize] += 1;
            if t.owns(p) {
                owners[i as usize] += 1;
            }
        }
    }
    assert!(owners.iter().all(|&o| o == 1));
    // Points within the margin of an inner border appear in both tiles.
    let near_border = pts
        .iter()
        .enumerate()
        .filter(|(_, p)| (p.x - 4.0).abs() < 0.2 && (p.y - 4.0).abs() > 0.3)
        .map(|(i, _)| i);
    for i in near_border {
        assert!(
            seen[i] >= 2,
            "point {i} at {:?} in {} tiles",
            pts[i],
            seen[i]
        );
    }
    let div = tile_cloud(
        &pts,
        &TileParams {
            size: TileSize::Divisions([3, 3, 3]),
            overlap: 0.0,
        },
    )
    .unwrap();
    assert_eq!(
        div.iter().map(|t| t.indices.len()).sum::<usize>(),
        pts.len()
    );
    assert!(div.len() <= 27 && div.len() > 20);
    assert!(tile_cloud(
        &pts,
        &TileParams {
            size: TileSize::Divisions([0, 1, 1]),
            overlap: 0.0
        }
    )
    .is_err());
    assert!(tile_cloud(
        &pts,
        &TileParams {
            size: TileSize::Metres([1.0, -1.0, 1.0]),
            overlap: 0.0
        }
    )
    .is_err());
}

#[test]
fn outlier_filters_remove_injected_outliers() {
    let mut r = rng(13);
    let mut pts = noisy_plane(
        &mut r,
        20_000,
        Point3::origin(),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
        0.001,
    );
    let clean = pts.len();
    for _ in 0..200 {
        pts.push(Point3::new(
            r.gen_range(-1.0..3.0),
            r.gen_range(-1.0..3.0),
            r.gen_range(0.2..2.0),
        ));
    }
    let index = KnnIndex::build(&pts).unwrap();
    let sor = statistical_outliers(
        &pts,
        &index,
        &StatisticalParams {
            k: 16,
            std_mul: 1.0,
        },
    )
    .unwrap();
    let outliers_kept = sor.keep[clean..].iter().filter(|&&k| k).count();
    let inliers_lost = sor.keep[..clean].iter().filter(|&&k| !k).count();
    assert_eq!(
        outliers_kept, 0,
        "SOR kept {outliers_kept} injected outliers"
    );
    assert!(
        inliers_lost < clean / 50,
        "SOR removed {inliers_lost} plane points"
    );
    let rad = radius_outliers(&pts, &index, 0.05, 4).unwrap();
    assert_eq!(rad.keep[clean..].iter().filter(|&&k| k).count(), 0);
    assert!(rad.keep[..clean].iter().filter(|&&k| !k).count() < 10);
    let mut cloud = PointCloud::from_points(pts.clone());
    assert_eq!(cloud.retain_mask(&sor.keep).unwrap(), sor.removed);
    assert_eq!(cloud.len(), pts.len() - sor.removed);
    // Boxes: inner keeps the inside, outer the complement.
    let b = Aabb::new(Point3::new(0.0, 0.0, -0.1), Point3::new(1.0, 1.0, 0.1));
    let inner = crop_box(&pts, &b, true);
    let outer = crop_box(&pts, &b, false);
    assert_eq!(inner.removed + outer.removed, pts.len());
    assert!((inner.keep.iter().filter(|&&k| k).count() as f32 - clean as f32 / 4.0).abs() < 400.0);
    assert!(statistical_outliers(&pts, &index, &StatisticalParams { k: 0, std_mul: 1.0 }).is_err());
    assert!(radius_outliers(&pts, &index, -1.0, 3).is_err());
}
