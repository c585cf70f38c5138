<?xml version="1.0"?>
<!-- Written by examples/robots/dh_to_urdf.py from the published kinematic table (README.md). -->
<robot name="franka_panda">
  <link name="base_link">
    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 0.18650000000000003" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.293"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.33300000000000002" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1749999999999998" effort="100"/>
  </joint>
  <link name="link1">
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7627999999999999" upper="1.7627999999999999" velocity="2.1749999999999998" effort="100"/>
  </joint>
  <link name="link2">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.158 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.316"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1749999999999998" effort="100"/>
  </joint>
  <link name="link3">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0.041250000000000002 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.06" length="0.0825"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.082500000000000004 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718000000000001" upper="-0.069800000000000001" velocity="2.1749999999999998" effort="100"/>
  </joint>
  <link name="link4">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="-0.041250000000000009 0.192 0" rpy="-1.5707963267948966 -0.21162680876562981 0.21162680876562978"/><geometry><cylinder radius="0.055" length="0.392762333"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="-0.082500000000000004 0.38400000000000001 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6099999999999999" effort="100"/>
  </joint>
  <link name="link5">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.017500000000000002" upper="3.7524999999999999" velocity="2.6099999999999999" effort="100"/>
  </joint>
  <link name="link6">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.043999999999999997 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.088"/></geometry></collision>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/><child link="link7"/>
    <origin xyz="0.087999999999999995 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6099999999999999" effort="100"/>
  </joint>
  <link name="link7">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0 0 0.053499999999999999" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.107"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link7"/><child link="flange"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
