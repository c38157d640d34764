# obstacle_mapper parameters (ROS 2 parameter YAML): the library defaults, spelled out.
# Why each value: nodes/obstacle_mapper/README.md ("Defaults and why").
/**:
  ros__parameters:
    map_frame: map
    odom_frame: odom
    base_frame: base_link
    laser_frame: ""             # "" = the scan's frame_id (front_laser / lidar2d_0_laser)
    scan_topic: /scan
    wall_band_m: 0.075
    gate_band: surface          # dilated for maps built from scans (thick walls)
    gate_threshold: 0.75
    min_valid_returns: 100
    near_wall_m: 0.15
    min_constraint: 30.0
    direction_threshold: 0.5
    max_integration_range_m: 8.0
    no_return_clear_m: 0.0
    clear_margin_m: 0.04
    min_blob_cells: 3
    unseen_near_obstacle_m: 1.0   # free cells no ray crossed near a blob -> unknown
    evidence:
      hit: 0.85
      miss: 0.4
      min: -2.0
      max: 3.5
      min_evidence: 1.0
      min_persistence_s: 1.0
    publish_period_s: 1.0
    tf_max_wait_s: 0.2
    tf_extrapolation_s: 0.1
