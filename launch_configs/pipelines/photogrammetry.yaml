# Drone photogrammetry clouds (seed paper 6.2.1): only tops and sides seen, no underside, noisy
# surfaces. Wider tolerances, more normal slack, merge across longer gaps, no bend fits.
name: photogrammetry
description: Drone photogrammetry clouds with no underside (outdoor plant), noisy surfaces
components:
  - project_setup: { name: photogrammetry pipes, units: metre, frame: map }
  - tiling: { size: [15.0, 15.0, 15.0], overlap: 1.0 }
  - lod: { size: 0.015 }
  - filtering:
      statistical: { k: 20, std_mul: 2.0 }
  - normals: { k: 24 }
  - segmentation: { k: 20, theta_th: 10.0, curvature_th: 0.15, min_size: 80, max_curvature: 0.33 }
  - cylinders: { min_radius: 0.04, max_radius: 0.8, tolerance: 0.02, normal_angle_deg: 35, max_iterations: 800, min_inliers: 80 }
  - scan_to_geometry: { catalogue: asme_b36_10, snap_abs: 0.01, snap_rel: 0.08, min_length: 0.6 }
  - merge_geometry: { angle_deg: 4.0, distance_rel: 0.4, min_distance: 0.03, max_gap: 5.0, radius_rel: 0.15 }
  - elbows: { reach_rel: 5.0, reach_abs: 0.8, min_angle_deg: 15, max_angle_deg: 120 }
  - geometry_to_bim: { rules: default }
