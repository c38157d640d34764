<!-- ROS 2 XML launch equivalent of site.yaml, for deployments that use `ros2 launch` next to
     Nav2 (binaries installed into a ROS 2 package `bimscan`, see demo.launch.xml). Paths are
     relative to the working directory, as in site.yaml. -->
<launch>
  <node pkg="bimscan" exec="map_builder" name="map_builder">
    <param name="model" value="bim/models/demo_site.ifc"/>
  </node>
  <node pkg="bimscan" exec="station_planner" name="station_planner">
    <param name="params_file" value="launch_configs/params/station_planner.yaml"/>
  </node>
  <node pkg="bimscan" exec="scan_station" name="scan_station">
    <param name="scene_ifc" value="bim/models/demo_site.ifc"/>
    <param name="world" value="launch_configs/demo/hidden_obstacles.yaml"/>
    <param name="store_dir" value="out/site/scans"/>
    <param name="time_scale" value="0.0"/>
  </node>
  <node pkg="bimscan" exec="cloud_merger" name="cloud_merger">
    <param name="store_dir" value="out/site/scans"/>
    <param name="output_dir" value="out/site/merged"/>
  </node>
  <node pkg="bimscan" exec="pipe_extractor" name="pipe_extractor"/>
  <node pkg="bimscan" exec="wall_extractor" name="wall_extractor"/>
</launch>
