# Plant piping (seed paper 6.2.3: large scans, 20-50 cm pipes): coarse 2 cm LoD, big tiles,
# large radii, ASME catalogue.
name: plant_piping
description: Process plant / factory piping, large scans, radii 30-500 mm
components:
  - project_setup: { name: plant piping, units: metre, frame: map }
  - tiling: { size: [12.0, 12.0, 12.0], overlap: 1.0 }
  - lod: { size: 0.02 }
  - filtering:
      statistical: { k: 12, std_mul: 3.0 }
  - normals: { k: 16 }
  - segmentation: { k: 16, theta_th: 7.0, curvature_th: 0.1, min_size: 50, max_curvature: 0.3 }
  - cylinders: { min_radius: 0.03, max_radius: 0.6, tolerance: 0.012, normal_angle_deg: 25, min_inliers: 50 }
  - scan_to_geometry: { catalogue: asme_b36_10, snap_abs: 0.006, snap_rel: 0.05, min_length: 0.4 }
  - merge_geometry: { angle_deg: 3.0, distance_rel: 0.3, min_distance: 0.02, max_gap: 4.0, radius_rel: 0.1 }
  - elbows: { reach_rel: 5.0, reach_abs: 0.5, min_angle_deg: 15, max_angle_deg: 120 }
  - geometry_to_bim: { rules: default }
