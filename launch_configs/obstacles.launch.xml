<!-- ROS 2 XML launch equivalent of obstacles.yaml (sim_base + obstacle_mapper +
     station_planner); relative paths as in obstacles.yaml: run from the repository root. -->
<launch>
  <node pkg="bimscan" exec="sim_base" name="sim_base">
    <param name="scenario" value="launch_configs/params/sim_base_fzk.yaml"/>
    <param name="drive_route" value="true"/>
  </node>
  <node pkg="bimscan" exec="obstacle_mapper" name="obstacle_mapper">
    <param from="$(find-pkg-share bimscan)/launch_configs/params/obstacle_mapper.yaml"/>
  </node>
  <node pkg="bimscan" exec="station_planner" name="station_planner">
    <param name="params_file" value="launch_configs/params/station_planner.yaml"/>
  </node>
</launch>
