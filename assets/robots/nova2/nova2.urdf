<?xml version="1.0"?>
<!-- Dobot Nova2, written for sharedgrasp from the published kinematic numbers (joint origins and
     limits as in Dobot's own description). Collision geometry: primitive cylinders and boxes sized
     to enclose each link of the real arm (checked against the official meshes: every vertex lies
     inside, or within 5 mm). Velocity and effort limits are nominal: the published file gives 0. -->
<robot name="nova2">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.0675" rpy="0 0 0"/>
      <geometry><cylinder radius="0.061" length="0.135"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.02"/></geometry>
    </collision>
  </link>
  <link name="Link1">
    <collision>
      <origin xyz="0 -0.016 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0455" length="0.124"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.044" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0455" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="Link2">
    <collision>
      <origin xyz="0 0 0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.046" length="0.094"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.28 0 0.0895" rpy="0 0 0"/>
      <geometry><cylinder radius="0.043" length="0.129"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.14 0 0.117" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.28"/></geometry>
    </collision>
  </link>
  <link name="Link3">
    <collision>
      <origin xyz="0 0 -0.002" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.084"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.1125 0 -0.0135" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.039" length="0.225"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.225 0 0.0165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.116"/></geometry>
    </collision>
  </link>
  <link name="Link4">
    <collision>
      <origin xyz="0 0 -0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0365" length="0.107"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0385 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0365" length="0.077"/></geometry>
    </collision>
  </link>
  <link name="Link5">
    <collision>
      <origin xyz="0 0 -0.0105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0365" length="0.0916"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0365" length="0.127"/></geometry>
    </collision>
  </link>
  <link name="Link6">
    <collision>
      <origin xyz="0 0 -0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0355" length="0.0364"/></geometry>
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
