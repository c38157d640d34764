# General-purpose pipe pipeline: any indoor or plant terrestrial scan in metres.
# Components run in this order; leave one out to skip it; override any value on the command
# line with -p component.key=value (e.g. -p segmentation.theta_th=4).
name: default
description: General-purpose pipe extraction for indoor and plant laser scans (metres)
components:
  - project_setup: { name: bimscan pipes, units: metre, frame: map }
  - tiling: { size: [8.0, 8.0, 8.0], overlap: 0.5 }
  - lod: { size: 0.008 }
  - filtering:
      statistical: { k: 16, std_mul: 3.0 }
  - normals: { k: 16 }
  - segmentation: { k: 16, theta_th: 9.0, curvature_th: 0.12, min_size: 60, min_curvature: 0.0, max_curvature: 0.3, max_cylinders_per_segment: 12 }
  - cylinders: { min_radius: 0.008, max_radius: 0.35, tolerance: 0.006, normal_angle_deg: 25, max_iterations: 400, min_inliers: 60, max_normal_concentration: 0.6 }
  - scan_to_geometry: { catalogue: asme_b36_10, snap_abs: 0.0025, snap_rel: 0.05, min_length: 0.15 }
  - merge_geometry: { angle_deg: 3.0, distance_rel: 0.35, min_distance: 0.012, max_gap: 2.5, radius_rel: 0.12 }
  - elbows: { reach_rel: 6.0, reach_abs: 0.25, min_angle_deg: 15, max_angle_deg: 120 }
  - geometry_to_bim: { rules: default }
