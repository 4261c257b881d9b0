<?xml version="1.0"?>
<package format="2">
  <name>drake_osc</name>
  <version>0.1.0</version>
  <description>Models of the drake_osc simulation: PUMA 560, F/T sensor and tool, surface.</description>
  <maintainer email="drake_osc@example.invalid">drake_osc</maintainer>
  <license>BSD-3-Clause</license>
</package>
