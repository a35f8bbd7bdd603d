<?xml version="1.0" encoding="UTF-8"?>
<!-- An on-ramp onto a two-lane highway (muacp's bundled SUMO example). The network
     on_ramp.net.xml is built from this file, on_ramp.edg.xml and on_ramp.con.xml by
     netconvert; docs/guide/real-roads.md gives the command. -->
<nodes>
    <node id="west" x="-600.0" y="0.0"/>
    <node id="ramp_start" x="-300.0" y="-52.0"/>
    <node id="merge_start" x="0.0" y="0.0"/>
    <node id="merge_end" x="250.0" y="0.0"/>
    <node id="east" x="996.815" y="241.762"/>
</nodes>
