<!-- ROS 2 XML launch equivalent of demo.yaml, for deployments that use `ros2 launch` next to
     Nav2 (install the bimscan binaries into a ROS 2 package `bimscan`, e.g. with colcon and an
     ament_cmake package that installs target/release/* to lib/bimscan). -->
<launch>
  <node pkg="bimscan" exec="runtime_demo" name="talker" namespace="/demo" args="talker" respawn="true" respawn_delay="1.0">
    <param from="$(find-pkg-share bimscan)/launch_configs/params/demo.yaml"/>
    <param name="count" value="1000"/>
  </node>
  <node pkg="bimscan" exec="runtime_demo" name="listener" namespace="/demo" args="listener">
    <param from="$(find-pkg-share bimscan)/launch_configs/params/demo.yaml"/>
    <param name="expect" value="3"/>
    <remap from="/map" to="/map"/>
  </node>
</launch>
