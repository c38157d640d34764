# The bimscan graph on the bundled default site (bim/models/demo_site.ifc), without the
# lidar loop (see the obstacle launch files for sim_base + obstacle_mapper):
#   map_builder     -> /map, /bim/walls, /bim/doors (latched), ~/build_map, /map_server/map
#   station_planner <- /map, /map_updated; -> /scan_stations, ~/plan_stations
#   scan_station    ScanStation action /scan_station over the simulated S70 -> out/site/scans
#   cloud_merger    ~/merge: out/site/scans -> out/site/merged/site.ply, /site_cloud
#   pipe_extractor  ~/extract_pipes;  wall_extractor  ~/inspect_walls
# Run from the repository root (paths are relative to it):
#   bimscan launch launch_configs/site.yaml
launch:
  - node:
      exec: map_builder
      name: map_builder
      param:
        - {name: model, value: bim/models/demo_site.ifc}
      required: true
  - node:
      exec: station_planner
      name: station_planner
      param:
        - {name: params_file, value: launch_configs/params/station_planner.yaml}
  - node:
      exec: scan_station
      name: scan_station
      param:
        - {name: scene_ifc, value: bim/models/demo_site.ifc}
        - {name: world, value: launch_configs/demo/hidden_obstacles.yaml}
        - {name: store_dir, value: out/site/scans}
        - {name: time_scale, value: 0.0}
  - node:
      exec: cloud_merger
      name: cloud_merger
      param:
        - {name: store_dir, value: out/site/scans}
        - {name: output_dir, value: out/site/merged}
  - node:
      exec: pipe_extractor
      name: pipe_extractor
  - node:
      exec: wall_extractor
      name: wall_extractor
