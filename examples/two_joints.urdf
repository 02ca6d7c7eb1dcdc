<?xml version="1.0"?>
<!-- A two-joint arm with the joint names of examples/two_joints.yaml (written for the
     docs, not a product's description): joint ranges and velocity limits in rad and
     rad/s, as every URDF has them. The fixed tool flange and the gripper's mimic
     finger are not commanded joints; the drake: element is an extension (its prefix
     is not even declared), ignored. -->
<robot name="two_joints">
  <link name="base_link"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="tool"/>
  <link name="finger_left"/>
  <link name="finger_right"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" velocity="1.0" effort="150"/>
    <drake:rotor_inertia value="0.02"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0.0" velocity="0.8" effort="80"/>
  </joint>
  <joint name="tool_flange" type="fixed">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0 0 0.35"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="tool"/>
    <child link="finger_left"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.04" velocity="0.1" effort="20"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="tool"/>
    <child link="finger_right"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.0" upper="0.04" velocity="0.1" effort="20"/>
    <mimic joint="finger_left_joint"/>
  </joint>
</robot>
