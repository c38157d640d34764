<?xml version="1.0"?>
<!--
  Clearpath Ridgeback (R100) as bimscan simulates and drives it.

  Dimensions and joint origins follow ridgeback/ridgeback (melodic-devel)
  ridgeback_description/urdf/ridgeback.urdf.xacro and accessories.urdf.xacro, collected in
  ../shared/reference/hardware.md: chassis 960 x 793 x 311 mm, wheels r 0.0759 m at x +-0.319,
  y +-0.2755, the front Hokuyo UST-10LX on chassis_link at (0.3932, 0, 0.2330), the riser at
  z 0.220 and mid_mount 0.060 above it (0.28 m above base_link). The FARO Focus S70 stands on
  a tripod adapter on mid_mount; its height (1.0 m above the deck) is bimscan's default and
  is a guess to be replaced by the real mount.

  The collision box of chassis_link is the navigation footprint Clearpath uses
  (costmap_common_params.yaml: +-0.48 x +-0.40 m); sim_base and the station planner read it
  from here. The floor is at z = -0.0259 m in base_link (wheel centre z 0.050, radius 0.0759).
-->
<robot name="ridgeback">
  <link name="base_link"/>

  <joint name="base_link_joint" type="fixed">
    <parent link="base_link"/>
    <child link="chassis_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="chassis_link">
    <inertial>
      <origin xyz="0.012 0.002 0.067" rpy="0 0 0"/>
      <mass value="165.304"/>
      <inertia ixx="4.4744" ixy="0.03098" ixz="0.003647" iyy="7.1624" iyz="0.1228" izz="4.6155"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1296" rpy="0 0 0"/>
      <geometry><box size="0.960 0.793 0.311"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.1296" rpy="0 0 0"/>
      <geometry><box size="0.960 0.800 0.311"/></geometry>
    </collision>
  </link>

  <joint name="axle_joint" type="fixed">
    <parent link="chassis_link"/>
    <child link="axle_link"/>
    <origin xyz="0 0 0.050" rpy="0 0 0"/>
  </joint>
  <link name="axle_link"/>

  <joint name="front_rocker" type="revolute">
    <parent link="axle_link"/>
    <child link="front_rocker_link"/>
    <origin xyz="0.319 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.087" upper="0.087" effort="0" velocity="0"/>
  </joint>
  <link name="front_rocker_link"/>

  <joint name="rear_rocker" type="fixed">
    <parent link="axle_link"/>
    <child link="rear_rocker_link"/>
    <origin xyz="-0.319 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rear_rocker_link"/>

  <joint name="front_left_wheel" type="continuous">
    <parent link="front_rocker_link"/>
    <child link="front_left_wheel_link"/>
    <origin xyz="0 0.2755 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="front_left_wheel_link">
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0759" length="0.079"/></geometry></visual>
  </link>
  <joint name="front_right_wheel" type="continuous">
    <parent link="front_rocker_link"/>
    <child link="front_right_wheel_link"/>
    <origin xyz="0 -0.2755 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="front_right_wheel_link">
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0759" length="0.079"/></geometry></visual>
  </link>
  <joint name="rear_left_wheel" type="continuous">
    <parent link="rear_rocker_link"/>
    <child link="rear_left_wheel_link"/>
    <origin xyz="0 0.2755 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="rear_left_wheel_link">
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0759" length="0.079"/></geometry></visual>
  </link>
  <joint name="rear_right_wheel" type="continuous">
    <parent link="rear_rocker_link"/>
    <child link="rear_right_wheel_link"/>
    <origin xyz="0 -0.2755 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="rear_right_wheel_link">
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.0759" length="0.079"/></geometry></visual>
  </link>

  <joint name="imu_joint" type="fixed">
    <parent link="chassis_link"/>
    <child link="imu_link"/>
    <origin xyz="0.2085 -0.2902 0.1681" rpy="0 0 0"/>
  </joint>
  <link name="imu_link"/>

  <joint name="riser_link_joint" type="fixed">
    <parent link="chassis_link"/>
    <child link="riser_link"/>
    <origin xyz="0 0 0.220" rpy="0 0 0"/>
  </joint>
  <link name="riser_link"/>

  <joint name="mid_mount_joint" type="fixed">
    <parent link="riser_link"/>
    <child link="mid_mount"/>
    <origin xyz="0 0 0.060" rpy="0 0 0"/>
  </joint>
  <link name="mid_mount"/>

  <!-- Hokuyo UST-10LX, accessories/hokuyo_ust-10lx_mount.urdf.xacro (front variant). -->
  <joint name="front_laser_joint" type="fixed">
    <parent link="chassis_link"/>
    <child link="front_laser"/>
    <origin xyz="0.3932 0 0.2330" rpy="0 0 0"/>
  </joint>
  <link name="front_laser">
    <visual>
      <origin xyz="0 0 -0.0474" rpy="0 0 0"/>
      <geometry><box size="0.050 0.050 0.070"/></geometry>
    </visual>
  </link>

  <!-- FARO Focus S70 on a tripod adapter: scan centre 1.0 m above the deck (assumed). -->
  <joint name="scanner_mount_joint" type="fixed">
    <parent link="mid_mount"/>
    <child link="scanner_mount"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="scanner_mount"/>
  <joint name="faro_joint" type="fixed">
    <parent link="scanner_mount"/>
    <child link="faro_scanner"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
  </joint>
  <link name="faro_scanner">
    <visual>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><box size="0.240 0.183 0.230"/></geometry>
    </visual>
  </link>
</robot>
