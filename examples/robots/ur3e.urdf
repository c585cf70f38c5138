<?xml version="1.0"?>
<!-- Written by examples/robots/dh_to_urdf.py from the published kinematic table (README.md). -->
<robot name="ur3e">
  <link name="base_link">
    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.04"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="100"/>
  </joint>
  <link name="link1">
    <collision><origin xyz="0 0 0.10342500000000002" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.09685"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.15185000000000001" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="3.1415926535897931" effort="100"/>
  </joint>
  <link name="link2">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="-0.12177499999999999 0 0" rpy="0 -1.5707963267948966 0"/><geometry><cylinder radius="0.045" length="0.24355"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="-0.24354999999999999 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415926535897931" upper="3.1415926535897931" velocity="3.1415926535897931" effort="100"/>
  </joint>
  <link name="link3">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
    <collision><origin xyz="-0.1066 0 0" rpy="0 -1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.2132"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="-0.2132 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="6.2831853071795862" effort="100"/>
  </joint>
  <link name="link4">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0 0 0.065525" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.13105"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.13105" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="6.2831853071795862" effort="100"/>
  </joint>
  <link name="link5">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0 0 0.042674999999999998" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.08535"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.085349999999999995" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831853071795862" upper="6.2831853071795862" velocity="6.2831853071795862" effort="100"/>
  </joint>
  <link name="link6">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
    <collision><origin xyz="0 0 0.046050000000000008" rpy="0 0 0"/><geometry><cylinder radius="0.032" length="0.0921"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0 0 0.092100000000000001" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
