<?xml version="1.0"?>
<!-- Dobot Nova2, written for sharedgrasp from the published kinematic numbers (joint origins and
     limits as in Dobot's own description). Collision geometry: primitive cylinders and boxes that
     enclose each link of the real arm: grown by sharedgrasp's covering rule (collision/enclose.rs)
     until every triangle of Dobot's official meshes lies inside them, with 0.01 mm to spare.
     Velocity and effort limits are nominal: the published file gives 0. -->
<robot name="nova2">
  <link name="base_link">
    <collision>
      <origin xyz="0.000000 0.000000 0.067495" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06456" length="0.13502"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.000000 0.000000 0.011956" rpy="0 0 0"/>
      <geometry><box size="0.12000 0.12000 0.02393"/></geometry>
    </collision>
  </link>
  <link name="Link1">
    <collision>
      <origin xyz="0.000000 -0.016000 0.000000" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04581" length="0.12400"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.000000 0.000000 -0.044000" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05060" length="0.09000"/></geometry>
    </collision>
  </link>
  <link name="Link2">
    <collision>
      <origin xyz="0.000000 0.000000 0.107500" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04920" length="0.09400"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.280000 0.000000 0.089245" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04487" length="0.12951"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.140000 0.000000 0.117000" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05277" length="0.28001"/></geometry>
    </collision>
  </link>
  <link name="Link3">
    <collision>
      <origin xyz="0.000000 0.000000 -0.002000" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04336" length="0.08400"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.112500 0.000000 -0.013500" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04732" length="0.22500"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.225000 0.000000 0.016505" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03800" length="0.11602"/></geometry>
    </collision>
  </link>
  <link name="Link4">
    <collision>
      <origin xyz="0.000000 0.000000 -0.018000" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04154" length="0.10700"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.000000 -0.038500 0.000000" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03866" length="0.07700"/></geometry>
    </collision>
  </link>
  <link name="Link5">
    <collision>
      <origin xyz="0.000000 0.000000 -0.010500" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04391" length="0.09160"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.000000 0.001500 0.000000" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03785" length="0.12700"/></geometry>
    </collision>
  </link>
  <link name="Link6">
    <collision>
      <origin xyz="0.000000 0.000000 -0.018000" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03550" length="0.03640"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0.2234" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="Link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="50" velocity="3.14"/>
  </joint>
  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 1.5708 0"/>
    <parent link="Link1"/>
    <child link="Link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="3.14"/>
  </joint>
  <joint name="joint3" type="revolute">
    <origin xyz="-0.28 0 0" rpy="0 0 0"/>
    <parent link="Link2"/>
    <child link="Link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.79" upper="2.79" effort="30" velocity="3.14"/>
  </joint>
  <joint name="joint4" type="revolute">
    <origin xyz="-0.22501 0 0.1175" rpy="0 0 -1.5708"/>
    <parent link="Link3"/>
    <child link="Link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="10" velocity="3.14"/>
  </joint>
  <joint name="joint5" type="revolute">
    <origin xyz="0 -0.12 0" rpy="1.5708 0 0"/>
    <parent link="Link4"/>
    <child link="Link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="10" velocity="3.14"/>
  </joint>
  <joint name="joint6" type="revolute">
    <origin xyz="0 0.088004 0" rpy="-1.5708 0 0"/>
    <parent link="Link5"/>
    <child link="Link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="10" velocity="3.14"/>
  </joint>
</robot>
