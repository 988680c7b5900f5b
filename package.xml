<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>ThreePlanes Workbench</name>
  <description>Calibrate a six-track parallel robot with a coordinate measuring machine by the three-planes method: fit the machined planes, measure poses, identify the 60 geometric parameters, drive the robot over a serial line. Supported and tested: FreeCAD 0.20 (0.20.2 on Debian 12, Python 3.11, numpy 1.24) and FreeCAD 1.0 (1.0.0 on Debian 13, Python 3.13, numpy 2.2).</description>
  <version>0.1.0</version>
  <date>2026-12-12</date>
  <maintainer email="dev@threeplanes.invalid">ThreePlanes developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <icon>resources/icons/ThreePlanesWorkbench.svg</icon>
  <tag>calibration</tag>
  <tag>metrology</tag>
  <tag>robotics</tag>
  <content>
    <workbench>
      <name>ThreePlanes</name>
      <classname>ThreePlanesWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>resources/icons/ThreePlanesWorkbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
    </workbench>
  </content>
</package>
