<?xml version="1.0" encoding="UTF-8"?>
<!-- The ramp feeds the acceleration lane (merge lane 0), the highway its lanes 1 and 2; the
     acceleration lane has no successor: it ends where merge ends. -->
<connections>
    <connection from="main_in" to="merge" fromLane="0" toLane="1"/>
    <connection from="main_in" to="merge" fromLane="1" toLane="2"/>
    <connection from="ramp" to="merge" fromLane="0" toLane="0"/>
    <connection from="merge" to="main_out" fromLane="1" toLane="0"/>
    <connection from="merge" to="main_out" fromLane="2" toLane="1"/>
</connections>
