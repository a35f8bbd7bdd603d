<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-22T15:57:37.334924+00:00 by Eclipse SUMO netconvert 1.29.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="on_ramp.nod.xml"/>
        <edge-files value="on_ramp.edg.xml"/>
        <connection-files value="on_ramp.con.xml"/>
    </input>

    <output>
        <output-file value="lh.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
        <lefthand value="true"/>
    </processing>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" lefthand="true" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-600.00,-52.00,996.81,241.76" origBoundary="-600.00,-52.00,996.82,241.76" projParameter="!"/>

    <edge id=":merge_end_0" function="internal">
        <lane id=":merge_end_0_0" index="0" speed="25.00" length="8.00" width="3.50" shape="246.00,5.25 254.00,5.25"/>
        <lane id=":merge_end_0_1" index="1" speed="25.00" length="8.00" width="3.50" shape="246.00,1.75 254.00,1.75"/>
    </edge>
    <edge id=":merge_start_0" function="internal">
        <lane id=":merge_start_0_0" index="0" speed="25.00" length="31.22" width="3.50" shape="26.28,5.25 57.50,5.25"/>
        <lane id=":merge_start_0_1" index="1" speed="25.00" length="31.22" width="3.50" shape="26.28,1.75 57.50,1.75"/>
    </edge>
    <edge id=":merge_start_2" function="internal">
        <lane id=":merge_start_2_0" index="0" speed="23.50" length="59.49" width="3.50" shape="-0.22,-5.26 8.78,-2.81 24.88,1.98 42.85,6.65 57.50,8.75"/>
    </edge>

    <edge id="main_in" from="west" to="merge_start" priority="-1">
        <lane id="main_in_0" index="0" speed="25.00" length="626.28" width="3.50" shape="-600.00,5.25 26.28,5.25"/>
        <lane id="main_in_1" index="1" speed="25.00" length="626.28" width="3.50" shape="-600.00,1.75 26.28,1.75"/>
    </edge>
    <edge id="main_out" from="merge_end" to="east" priority="-1" shape="250.00,0.00 350.00,0.00 360.00,0.06 370.00,0.25 379.99,0.56 389.98,1.00 399.97,1.56 409.94,2.25 419.91,3.06 429.87,4.00 439.81,5.06 449.74,6.24 459.65,7.55 469.55,8.98 479.43,10.54 489.29,12.22 499.12,14.02 508.94,15.95 518.72,17.99 528.48,20.16 538.22,22.46 547.92,24.87 557.60,27.40 567.24,30.06 576.84,32.84 586.42,35.73 595.95,38.75 605.45,41.88 614.90,45.13 624.32,48.50 633.69,51.99 643.02,55.59 652.30,59.32 661.54,63.15 670.72,67.10 679.86,71.17 688.94,75.35 697.97,79.64 706.95,84.05 715.87,88.57 724.74,93.20 733.54,97.93 996.82,241.76">
        <lane id="main_out_0" index="0" speed="25.00" length="794.25" width="3.50" shape="254.00,5.25 350.00,5.25 359.93,5.31 369.87,5.50 379.79,5.81 389.72,6.24 399.64,6.80 409.55,7.49 419.45,8.29 429.34,9.22 439.22,10.28 449.09,11.45 458.93,12.75 468.77,14.17 478.58,15.72 488.38,17.39 498.14,19.18 507.90,21.10 517.61,23.12 527.31,25.28 536.98,27.56 546.62,29.96 556.24,32.47 565.81,35.11 575.35,37.87 584.87,40.75 594.34,43.75 603.77,46.86 613.16,50.08 622.52,53.43 631.83,56.90 641.10,60.47 650.32,64.18 659.50,67.99 668.61,71.91 677.69,75.95 686.72,80.11 695.69,84.37 704.61,88.75 713.47,93.24 722.28,97.84 731.04,102.55 994.30,246.37"/>
        <lane id="main_out_1" index="1" speed="25.00" length="794.25" width="3.50" shape="254.00,1.75 350.00,1.75 359.98,1.81 369.96,2.00 379.92,2.31 389.89,2.75 399.86,3.31 409.81,4.00 419.76,4.80 429.69,5.74 439.61,6.80 449.52,7.98 459.41,9.28 469.29,10.71 479.15,12.27 488.99,13.94 498.79,15.74 508.59,17.67 518.35,19.70 528.09,21.87 537.81,24.16 547.49,26.57 557.15,29.09 566.76,31.74 576.34,34.52 585.90,37.40 595.41,40.42 604.89,43.54 614.32,46.78 623.72,50.14 633.07,53.63 642.38,57.22 651.64,60.94 660.86,64.76 670.02,68.70 679.14,72.76 688.20,76.94 697.21,81.22 706.17,85.62 715.07,90.13 723.92,94.75 732.71,99.47 995.98,243.30"/>
    </edge>
    <edge id="merge" from="merge_start" to="merge_end" priority="-1">
        <lane id="merge_0" index="0" speed="25.00" length="188.50" width="3.50" acceleration="1" shape="57.50,8.75 246.00,8.75"/>
        <lane id="merge_1" index="1" speed="25.00" length="188.50" width="3.50" acceleration="1" shape="57.50,5.25 246.00,5.25"/>
        <lane id="merge_2" index="2" speed="25.00" length="188.50" width="3.50" shape="57.50,1.75 246.00,1.75"/>
    </edge>
    <edge id="ramp" from="ramp_start" to="merge_start" priority="-1" shape="-300.00,-52.00 -200.00,-37.00 -120.00,-23.00 -60.00,-14.50 0.00,-7.00">
        <lane id="ramp_0" index="0" speed="22.00" length="303.44" width="3.50" shape="-300.26,-50.27 -200.28,-35.27 -120.27,-21.27 -60.23,-12.77 -0.22,-5.26"/>
    </edge>

    <junction id="east" type="dead_end" x="996.82" y="241.76" incLanes="main_out_0 main_out_1" intLanes="" shape="993.46,247.90 996.82,241.76"/>
    <junction id="merge_end" type="priority" x="250.00" y="0.00" incLanes="merge_0 merge_1 merge_2" intLanes=":merge_end_0_0 :merge_end_0_1" shape="254.00,-0.00 254.00,7.00 250.96,7.91 249.04,9.59 247.81,10.24 246.00,10.50 246.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="merge_start" type="priority" x="0.00" y="0.00" incLanes="main_in_0 main_in_1 ramp_0" intLanes=":merge_start_0_0 :merge_start_0_1 :merge_start_2_0" shape="57.50,0.00 57.50,10.50 50.82,10.24 45.92,9.59 37.87,7.91 32.96,7.26 26.28,7.00 26.28,0.00 23.21,-0.50 18.96,-1.07 13.37,-1.79 6.79,-2.62 -0.43,-3.53 0.00,-7.00 11.14,-5.40 20.38,-3.81 28.68,-2.34 36.99,-1.13 46.28,-0.30">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="ramp_start" type="dead_end" x="-300.00" y="-52.00" incLanes="" intLanes="" shape="-300.00,-52.00 -300.52,-48.54"/>
    <junction id="west" type="dead_end" x="-600.00" y="0.00" incLanes="" intLanes="" shape="-600.00,0.00 -600.00,7.00"/>

    <connection from="main_in" to="merge" fromLane="0" toLane="1" via=":merge_start_0_0" dir="s" state="M"/>
    <connection from="main_in" to="merge" fromLane="1" toLane="2" via=":merge_start_0_1" dir="s" state="M"/>
    <connection from="merge" to="main_out" fromLane="1" toLane="0" via=":merge_end_0_0" dir="s" state="M"/>
    <connection from="merge" to="main_out" fromLane="2" toLane="1" via=":merge_end_0_1" dir="s" state="M"/>
    <connection from="ramp" to="merge" fromLane="0" toLane="0" via=":merge_start_2_0" dir="s" state="M"/>

    <connection from=":merge_end_0" to="main_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_end_0" to="main_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":merge_start_0" to="merge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_start_0" to="merge" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":merge_start_2" to="merge" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
