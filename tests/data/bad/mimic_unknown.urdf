<?xml version="1.0"?>
<robot name="mimic_unknown">
  <link name="base"/>
  <link name="f1"><inertial><mass value="0.1"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="prismatic">
    <parent link="base"/><child link="f1"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
    <mimic joint="j_typo" multiplier="1"/>
  </joint>
</robot>
