# The lidar loop in simulation (issue 8): sim_base drives the FZK-Haus scenario's route by
# itself (hidden obstacles, a person, localization faults) and publishes the BIM map on /map
# as the stand-in for map_builder; obstacle_mapper gates the scans and builds /map_updated;
# station_planner re-plans on it. Run from the repository root:
#   bimscan launch launch_configs/obstacles.yaml
# For goals from outside instead, drop drive_route and run `nav_goals` (NavigateToPose).
launch:
  - node:
      exec: sim_base
      name: sim_base
      param:
        - {name: scenario, value: launch_configs/params/sim_base_fzk.yaml}
        - {name: drive_route, value: true}
  - node:
      exec: obstacle_mapper
      name: obstacle_mapper
      param:
        - from: launch_configs/params/obstacle_mapper.yaml
  - node:
      exec: station_planner
      name: station_planner
      param:
        - {name: params_file, value: launch_configs/params/station_planner.yaml}
