# Indoor plumbing: small copper and steel pipes close to walls and ceilings; finer LoD, tighter
# tolerances, copper catalogue, plumbing rules.
name: indoor_plumbing
description: Indoor plumbing (copper / small steel, 6-55 mm radius) in rooms and shafts
components:
  - project_setup: { name: indoor plumbing, units: metre, frame: map }
  - tiling: { size: [6.0, 6.0, 6.0], overlap: 0.4 }
  - lod: { size: 0.005 }
  - filtering:
      statistical: { k: 16, std_mul: 2.5 }
  - normals: { k: 20 }
  - segmentation: { k: 16, theta_th: 12.0, curvature_th: 0.15, min_size: 40, max_curvature: 0.33 }
  - cylinders: { min_radius: 0.005, max_radius: 0.08, tolerance: 0.004, normal_angle_deg: 30, min_inliers: 40 }
  - scan_to_geometry: { catalogue: en_1057_copper, snap_abs: 0.0015, snap_rel: 0.05, min_length: 0.10, min_length_diameters: 2.0 }
  - merge_geometry: { angle_deg: 4.0, distance_rel: 0.4, min_distance: 0.008, max_gap: 1.5, radius_rel: 0.15 }
  - elbows: { reach_rel: 8.0, reach_abs: 0.15 }
  - geometry_to_bim: { rules: plumbing }
