<?xml version="1.0"?>
<!-- A small non-planar 3-DOF arm (yaw, shoulder pitch, elbow pitch) for the URDF simulation tests.
     Link inertias are full (non-diagonal) and CoMs off the link axes so that every coupling term is excited. -->
<robot name="spatial_3dof">
  <link name="base"/>
  <link name="turret">
    <inertial><origin xyz="0.01 -0.02 0.05"/><mass value="3.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0015" izz="0.015"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0.2 0.01 0.02"/><mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="0.0003" iyy="0.03" iyz="-0.0004" izz="0.028"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0.15 -0.01 0.0"/><mass value="1.2"/>
      <inertia ixx="0.002" ixy="-0.0002" ixz="0.0001" iyy="0.012" iyz="0.0002" izz="0.011"/></inertial>
  </link>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="200" velocity="10"/></joint>
  <joint name="shoulder" type="revolute"><parent link="turret"/><child link="upper"/>
    <origin xyz="0.02 0 0.12" rpy="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="200" velocity="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="200" velocity="10"/></joint>
</robot>
