<?xml version="1.0"?>
<robot name="missing_mesh">
  <link name="base">
    <visual><geometry><mesh filename="package://no_such_pkg/meshes/base.stl"/></geometry></visual>
  </link>
</robot>
