# station_planner / `bimscan plan --params` defaults (FARO Focus S70 on a Clearpath Ridgeback).
# Plain keys as here, or wrapped in `station_planner: ros__parameters:`.
scanner:
  min_range_m: 0.6              # S70 closest useful range
  max_range_m: 70.0             # S70 farthest range (point spacing limits it first)
  blind_cone_half_angle_deg: 30 # mirror covers -62.5..+90 deg: ~60 deg cone below
  # mount_height_m: 1.3         # default: from robot.urdf, else 1.3 m
  max_incidence_deg: 70.0       # Soudarissanane and Lindenbergh 2011
  angular_step_deg: 0.03515625  # resolution 1/4 (360 / 10240)
  max_point_spacing_m: 0.010    # 10 mm on the wall
robot:
  urdf: nodes/sim_base/urdf/ridgeback.urdf
  footprint_link: chassis_link
  scanner_link: faro_scanner
  length_m: 0.96                # used without a URDF
  width_m: 0.80
  padding_m: 0.0
rooms:
  door_width_m: 1.0             # widest door to close without bim.json
  door_margin_m: 0.05           # added to the widest BIM door
  min_room_area_m2: 1.0
candidate_spacing_m: 0.5
candidates_per_room: 40        # lattice spacing sqrt(area / this) ...
max_candidate_spacing_m: 3.0   # ... at most this (big open floors)
room_coverage_target: 0.98
floor_weight: 0.05
floor_sample_m: 0.25
min_overlap_wall_cells: 60      # 3 m of wall at 0.05 m cells ...
min_overlap_floor_m2: 2.0       # ... or 2 m2 of floor seen by both
tour_cell_m: 0.2
