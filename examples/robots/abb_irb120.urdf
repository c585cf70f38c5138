<?xml version="1.0"?>
<!-- Written by examples/robots/dh_to_urdf.py from the published kinematic table (README.md). -->
<robot name="abb_irb120">
  <link name="base_link">
    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><cylinder radius="0.08" length="0.04"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8797932657906435" upper="2.8797932657906435" velocity="4.3633231299858233" effort="100"/>
  </joint>
  <link name="link1">
    <collision><origin xyz="0 0 0.185" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.21"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.28999999999999998" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9198621771937625" upper="1.9198621771937625" velocity="4.3633231299858233" effort="100"/>
  </joint>
  <link name="link2">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.13500000000000001 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.055" length="0.27"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.27000000000000002 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.2217304763960306" velocity="4.3633231299858233" effort="100"/>
  </joint>
  <link name="link3">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.035000000000000003 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.07"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.070000000000000007 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7925268031909272" upper="2.7925268031909272" velocity="5.5850536063818543" effort="100"/>
  </joint>
  <link name="link4">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0 0 0.151" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.302"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.30199999999999999" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="5.5850536063818543" effort="100"/>
  </joint>
  <link name="link5">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 3.1415926535897931"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.9813170079773181" upper="6.9813170079773181" velocity="7.3303828583761845" effort="100"/>
  </joint>
  <link name="link6">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0 0.035999999999999997" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.072"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0 0 0.071999999999999995" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
