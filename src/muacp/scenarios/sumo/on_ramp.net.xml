<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-22T12:49:28.992174+00:00 by Eclipse SUMO netconvert 1.29.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="on_ramp.nod.xml"/>
        <edge-files value="on_ramp.edg.xml"/>
        <connection-files value="on_ramp.con.xml"/>
    </input>

    <output>
        <output-file value="on_ramp.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-600.00,-52.00,996.81,241.76" origBoundary="-600.00,-52.00,996.82,241.76" projParameter="!"/>

    <edge id=":merge_end_0" function="internal">
        <lane id=":merge_end_0_0" index="0" speed="25.00" length="8.00" width="3.50" shape="246.00,-5.25 254.00,-5.25"/>
        <lane id=":merge_end_0_1" index="1" speed="25.00" length="8.00" width="3.50" shape="246.00,-1.75 254.00,-1.75"/>
    </edge>
    <edge id=":merge_start_0" function="internal">
        <lane id=":merge_start_0_0" index="0" speed="23.50" length="3.22" width="3.50" shape="-1.49,-8.95 -0.54,-8.83 0.11,-8.78 0.76,-8.75 1.72,-8.75"/>
    </edge>
    <edge id=":merge_start_1" function="internal">
        <lane id=":merge_start_1_0" index="0" speed="25.00" length="3.22" width="3.50" shape="-1.50,-5.25 1.72,-5.25"/>
        <lane id=":merge_start_1_1" index="1" speed="25.00" length="3.22" width="3.50" shape="-1.50,-1.75 1.72,-1.75"/>
    </edge>

    <edge id="main_in" from="west" to="merge_start" priority="-1">
        <lane id="main_in_0" index="0" speed="25.00" length="598.50" width="3.50" shape="-600.00,-5.25 -1.50,-5.25"/>
        <lane id="main_in_1" index="1" speed="25.00" length="598.50" width="3.50" shape="-600.00,-1.75 -1.50,-1.75"/>
    </edge>
    <edge id="main_out" from="merge_end" to="east" priority="-1" shape="250.00,0.00 350.00,0.00 360.00,0.06 370.00,0.25 379.99,0.56 389.98,1.00 399.97,1.56 409.94,2.25 419.91,3.06 429.87,4.00 439.81,5.06 449.74,6.24 459.65,7.55 469.55,8.98 479.43,10.54 489.29,12.22 499.12,14.02 508.94,15.95 518.72,17.99 528.48,20.16 538.22,22.46 547.92,24.87 557.60,27.40 567.24,30.06 576.84,32.84 586.42,35.73 595.95,38.75 605.45,41.88 614.90,45.13 624.32,48.50 633.69,51.99 643.02,55.59 652.30,59.32 661.54,63.15 670.72,67.10 679.86,71.17 688.94,75.35 697.97,79.64 706.95,84.05 715.87,88.57 724.74,93.20 733.54,97.93 996.82,241.76">
        <lane id="main_out_0" index="0" speed="25.00" length="797.75" width="3.50" shape="254.00,-5.25 350.00,-5.25 360.07,-5.19 370.13,-5.00 380.19,-4.69 390.24,-4.24 400.30,-3.68 410.33,-2.99 420.37,-2.17 430.40,-1.22 440.40,-0.16 450.39,1.03 460.37,2.35 470.33,3.79 480.28,5.36 490.20,7.05 500.10,8.86 509.98,10.80 519.83,12.86 529.65,15.04 539.46,17.36 549.22,19.78 558.96,22.33 568.67,25.01 578.33,27.81 587.97,30.71 597.56,33.75 607.13,36.90 616.64,40.18 626.12,43.57 635.55,47.08 644.94,50.71 654.28,54.46 663.58,58.31 672.83,62.29 682.03,66.39 691.16,70.59 700.25,74.91 709.29,79.35 718.27,83.90 727.20,88.56 736.04,93.31 999.34,237.15"/>
        <lane id="main_out_1" index="1" speed="25.00" length="797.75" width="3.50" shape="254.00,-1.75 350.00,-1.75 360.02,-1.69 370.04,-1.50 380.06,-1.19 390.07,-0.75 400.08,-0.19 410.07,0.50 420.06,1.32 430.05,2.26 440.01,3.32 449.96,4.50 459.89,5.82 469.81,7.25 479.71,8.81 489.59,10.50 499.45,12.30 509.29,14.23 519.09,16.28 528.87,18.45 538.63,20.76 548.35,23.17 558.05,25.71 567.72,28.38 577.34,31.16 586.94,34.06 596.49,37.08 606.01,40.22 615.48,43.48 624.92,46.86 634.31,50.35 643.66,53.96 652.96,57.70 662.22,61.54 671.42,65.50 680.58,69.58 689.68,73.76 698.73,78.06 707.73,82.48 716.67,87.01 725.56,91.65 734.37,96.39 997.66,240.22"/>
    </edge>
    <edge id="merge" from="merge_start" to="merge_end" priority="-1">
        <lane id="merge_0" index="0" speed="25.00" length="244.28" width="3.50" acceleration="1" shape="1.72,-8.75 246.00,-8.75"/>
        <lane id="merge_1" index="1" speed="25.00" length="244.28" width="3.50" shape="1.72,-5.25 246.00,-5.25"/>
        <lane id="merge_2" index="2" speed="25.00" length="244.28" width="3.50" shape="1.72,-1.75 246.00,-1.75"/>
    </edge>
    <edge id="ramp" from="ramp_start" to="merge_start" priority="-1" shape="-300.00,-52.00 -200.00,-37.00 -120.00,-23.00 -60.00,-14.50 0.00,-7.00">
        <lane id="ramp_0" index="0" speed="22.00" length="301.64" width="3.50" shape="-299.74,-53.73 -199.72,-38.73 -119.73,-24.73 -59.77,-16.23 -1.49,-8.95"/>
    </edge>

    <junction id="east" type="dead_end" x="996.82" y="241.76" incLanes="main_out_0 main_out_1" intLanes="" shape="1000.18,235.62 996.82,241.76"/>
    <junction id="merge_end" type="priority" x="250.00" y="0.00" incLanes="merge_0 merge_1 merge_2" intLanes=":merge_end_0_0 :merge_end_0_1" shape="254.00,-0.00 254.00,-7.00 250.96,-7.91 249.04,-9.59 247.81,-10.24 246.00,-10.50 246.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="merge_start" type="priority" x="0.00" y="0.00" incLanes="ramp_0 main_in_0 main_in_1" intLanes=":merge_start_0_0 :merge_start_1_0 :merge_start_1_1" shape="1.72,0.00 1.72,-10.50 0.61,-10.51 0.22,-10.52 -0.17,-10.56 -0.64,-10.61 -1.27,-10.69 -1.70,-7.21 -1.50,-7.00 -1.50,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="ramp_start" type="dead_end" x="-300.00" y="-52.00" incLanes="" intLanes="" shape="-300.00,-52.00 -299.48,-55.46"/>
    <junction id="west" type="dead_end" x="-600.00" y="0.00" incLanes="" intLanes="" shape="-600.00,0.00 -600.00,-7.00"/>

    <connection from="main_in" to="merge" fromLane="0" toLane="1" via=":merge_start_1_0" dir="s" state="M"/>
    <connection from="main_in" to="merge" fromLane="1" toLane="2" via=":merge_start_1_1" dir="s" state="M"/>
    <connection from="merge" to="main_out" fromLane="1" toLane="0" via=":merge_end_0_0" dir="s" state="M"/>
    <connection from="merge" to="main_out" fromLane="2" toLane="1" via=":merge_end_0_1" dir="s" state="M"/>
    <connection from="ramp" to="merge" fromLane="0" toLane="0" via=":merge_start_0_0" dir="s" state="M"/>

    <connection from=":merge_end_0" to="main_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_end_0" to="main_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":merge_start_0" to="merge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_start_1" to="merge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_start_1" to="merge" fromLane="1" toLane="2" dir="s" state="M"/>

</net>
