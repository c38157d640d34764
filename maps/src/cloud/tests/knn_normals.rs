//! k-NN against brute force; normals and curvature on known-answer surfaces.

use super::common::{noisy_plane, rng};
use crate::cloud::normals::{estimate_normals, normal_from_points, NormalParams};
use crate::cloud::pca::eigen_symmetric;
use crate::cloud::KnnIndex;
use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use rand::Rng;

fn brute_knn(points: &[Point3<f32>], q: &Point3<f32>, k: usize) -> Vec<f32> {
    let mut d: Vec<f32> = points.iter().map(|p| (p - q).norm_squared()).collect();
    d.sort_by(f32::total_cmp);
    d.truncate(k);
    d
}

#[test]
fn knn_matches_brute_force() {
    let mut r = rng(1);
    let points: Vec<Point3<f32>> = (0..3000)
        .map(|_| Point3::new(r.gen(), r.gen(), r.gen::<f32>() * 0.1))
        .collect();
    let index = KnnIndex::build(&points).unwrap();
    let queries: Vec<Point3<f32>> = (0..50)
        .map(|_| Point3::new(r.gen(), r.gen(), r.gen()))
        .collect();
    let table = index.batch_nearest(&queries, 12);
    assert_eq!((table.k, table.len()), (12, 50));
    for (i, q) in queries.iter().enumerate() {
        let want = brute_knn(&points, q, 12);
        for (got, want) in table.row_sq_dists(i).iter().zip(&want) {
            assert!((got - want).abs() < 1e-6, "query {i}: {got} vs {want}");
        }
        for (j, &ix) in table.row(i).iter().enumerate() {
            assert!(
                ((points[ix as usize] - q).norm_squared() - table.row_sq_dists(i)[j]).abs() < 1e-6
            );
        }
        let within = index.within_radius(q, 0.1);
        let brute = points.iter().filter(|p| (*p - q).norm() <= 0.1).count();
        assert_eq!(within.len(), brute);
        let capped = index.nearest_within(q, 5, 0.1);
        assert_eq!(capped.len(), brute.min(5));
    }
    // Self-query finds itself first; tiny clouds give short rows; empty clouds give nothing.
    assert_eq!(index.nearest(&points[42], 1)[0].index, 42);
    let small = KnnIndex::build(&points[..3]).unwrap();
    assert_eq!(small.batch_nearest(&points[..3], 10).k, 3);
    let empty = KnnIndex::build(&[]).unwrap();
    assert!(
        empty.nearest(&points[0], 4).is_empty() && empty.within_radius(&points[0], 1.0).is_empty()
    );
    let err = KnnIndex::build(&[Point3::new(f32::NAN, 0.0, 0.0)]).unwrap_err();
    assert!(err.to_string().contains("not finite"), "{err}");
}

#[test]
fn eigen_solver_agrees_with_nalgebra() {
    let mut r = rng(3);
    for _ in 0..500 {
        let a = Matrix3::<f64>::from_fn(|_, _| r.gen_range(-1.0..1.0));
        let s = a * a.transpose();
        let e = eigen_symmetric(&s);
        let mut want: Vec<f64> = s.symmetric_eigen().eigenvalues.iter().copied().collect();
        want.sort_by(f64::total_cmp);
        for (g, w) in e.values.iter().zip(&want) {
            assert!(
                (g - w).abs() < 1e-9 * want[2].max(1.0),
                "{:?} vs {want:?}",
                e.values
            );
        }
        let residual = (s * e.smallest - e.smallest * e.values[0]).norm();
        assert!(residual < 1e-7 * want[2].max(1.0), "residual {residual}");
    }
}

#[test]
fn plane_normals_within_known_angle_and_oriented_to_viewpoint() {
    let mut r = rng(11);
    // A tilted 4 m x 3 m plane, 40k points (~3.3 mm spacing), 1 mm noise.
    let rot = Rotation3::from_euler_angles(0.3, -0.5, 1.1);
    let (u, v) = (
        rot * Vector3::new(4.0, 0.0, 0.0),
        rot * Vector3::new(0.0, 3.0, 0.0),
    );
    let truth = u.cross(&v).normalize();
    let points = noisy_plane(&mut r, 40_000, Point3::new(1.0, 2.0, 3.0), u, v, 0.001);
    let index = KnnIndex::build(&points).unwrap();
    let viewpoint = Point3::new(1.0, 2.0, 3.0) + truth * 5.0 + u * 0.5;
    let params = NormalParams {
        k: 24,
        radius: None,
        viewpoint: Some(viewpoint),
    };
    let n = estimate_normals(&points, &index, &params).unwrap();
    assert_eq!(n.valid_count(), points.len());
    let mut angles: Vec<f32> = n
        .normals
        .iter()
        .map(|m| m.dot(&truth).clamp(-1.0, 1.0).acos().to_degrees())
        .collect();
    angles.sort_by(f32::total_cmp);
    // Oriented: every normal on the viewpoint side, so angles near 0, never near 180.
    let median = angles[angles.len() / 2];
    let p99 = angles[angles.len() * 99 / 100];
    assert!(median < 5.0 && p99 < 15.0, "median {median} p99 {p99}");
    let mut curv = n.curvature.clone();
    curv.sort_by(f32::total_cmp);
    assert!(
        curv[curv.len() / 2] < 0.01,
        "plane curvature {}",
        curv[curv.len() / 2]
    );
}

#[test]
fn curvature_of_sphere_and_degenerate_neighbourhoods() {
    // Points on a 5 cm sphere.
    let mut r = rng(5);
    let pts: Vec<Point3<f32>> = (0..20_000)
        .map(|_| {
            let v = Vector3::new(
                r.gen_range(-1.0f32..1.0),
                r.gen_range(-1.0..1.0),
                r.gen_range(-1.0..1.0),
            );
            Point3::from(v.normalize() * 0.05)
        })
        .collect();
    let index = KnnIndex::build(&pts).unwrap();
    let n = estimate_normals(
        &pts,
        &index,
        &NormalParams {
            k: 30,
            ..Default::default()
        },
    )
    .unwrap();
    // Normals of a sphere are radial.
    let radial = pts
        .iter()
        .zip(&n.normals)
        .filter(|(p, m)| m.dot(&p.coords.normalize()).abs() > 0.98)
        .count();
    assert!(radial as f32 > 0.95 * pts.len() as f32, "{radial}");
    // Known answer: a k-neighbourhood of radius r on a sphere of radius R has surface
    // variation ~ r²/(24 R²); r² = k / (π density).
    let density = pts.len() as f32 / (4.0 * std::f32::consts::PI * 0.05f32.powi(2));
    let expected = 30.0 / (std::f32::consts::PI * density) / (24.0 * 0.05f32.powi(2));
    let mut curv = n.curvature.clone();
    curv.sort_by(f32::total_cmp);
    let median = curv[curv.len() / 2];
    assert!(
        median > 0.6 * expected && median < 1.6 * expected,
        "sphere curvature {median}, expected ~{expected}"
    );
    // Collinear and too-small neighbourhoods are NaN, not a made-up normal.
    let line: Vec<Point3<f32>> = (0..10)
        .map(|i| Point3::new(i as f32, 2.0 * i as f32, 0.0))
        .collect();
    assert!(normal_from_points(line[0], line.iter().copied())
        .0
        .x
        .is_nan());
    assert!(normal_from_points(line[0], line[..2].iter().copied())
        .1
        .is_nan());
    let err = estimate_normals(
        &pts,
        &index,
        &NormalParams {
            k: 2,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("`k`"), "{err}");
}
