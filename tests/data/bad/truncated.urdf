<?xml version="1.0"?>
<robot name="t">
  <link name="a">
    <visual><geometry><box size="1 1 1"/></geom