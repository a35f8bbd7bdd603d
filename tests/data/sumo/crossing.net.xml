<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-22T12:54:44.805091+00:00 by Eclipse SUMO netgenerate 1.29.0
<netgenerateConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netgenerateConfiguration.xsd">

    <grid_network>
        <grid value="true"/>
        <grid.number value="3"/>
        <grid.length value="100"/>
    </grid_network>

    <output>
        <output-file value="crossing.net.xml"/>
    </output>

    <building_defaults>
        <default.lanenumber value="2"/>
    </building_defaults>

    <tls_building>
        <tls.guess value="false"/>
    </tls_building>

    <junctions>
        <no-internal-links value="true"/>
    </junctions>

</netgenerateConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,200.00,200.00" origBoundary="0.00,0.00,200.00,200.00" projParameter="!"/>

    <edge id="A0A1" from="A0" to="A1" priority="-1">
        <lane id="A0A1_0" index="0" speed="13.89" length="100.00" shape="4.80,6.40 4.80,89.60"/>
        <lane id="A0A1_1" index="1" speed="13.89" length="100.00" shape="1.60,6.40 1.60,89.60"/>
    </edge>
    <edge id="A0B0" from="A0" to="B0" priority="-1">
        <lane id="A0B0_0" index="0" speed="13.89" length="100.00" shape="6.40,-4.80 89.60,-4.80"/>
        <lane id="A0B0_1" index="1" speed="13.89" length="100.00" shape="6.40,-1.60 89.60,-1.60"/>
    </edge>
    <edge id="A1A0" from="A1" to="A0" priority="-1">
        <lane id="A1A0_0" index="0" speed="13.89" length="100.00" shape="-4.80,89.60 -4.80,6.40"/>
        <lane id="A1A0_1" index="1" speed="13.89" length="100.00" shape="-1.60,89.60 -1.60,6.40"/>
    </edge>
    <edge id="A1A2" from="A1" to="A2" priority="-1">
        <lane id="A1A2_0" index="0" speed="13.89" length="100.00" shape="4.80,110.40 4.80,193.60"/>
        <lane id="A1A2_1" index="1" speed="13.89" length="100.00" shape="1.60,110.40 1.60,193.60"/>
    </edge>
    <edge id="A1B1" from="A1" to="B1" priority="-1">
        <lane id="A1B1_0" index="0" speed="13.89" length="100.00" shape="10.40,95.20 89.60,95.20"/>
        <lane id="A1B1_1" index="1" speed="13.89" length="100.00" shape="10.40,98.40 89.60,98.40"/>
    </edge>
    <edge id="A2A1" from="A2" to="A1" priority="-1">
        <lane id="A2A1_0" index="0" speed="13.89" length="100.00" shape="-4.80,193.60 -4.80,110.40"/>
        <lane id="A2A1_1" index="1" speed="13.89" length="100.00" shape="-1.60,193.60 -1.60,110.40"/>
    </edge>
    <edge id="A2B2" from="A2" to="B2" priority="-1">
        <lane id="A2B2_0" index="0" speed="13.89" length="100.00" shape="6.40,195.20 89.60,195.20"/>
        <lane id="A2B2_1" index="1" speed="13.89" length="100.00" shape="6.40,198.40 89.60,198.40"/>
    </edge>
    <edge id="B0A0" from="B0" to="A0" priority="-1">
        <lane id="B0A0_0" index="0" speed="13.89" length="100.00" shape="89.60,4.80 6.40,4.80"/>
        <lane id="B0A0_1" index="1" speed="13.89" length="100.00" shape="89.60,1.60 6.40,1.60"/>
    </edge>
    <edge id="B0B1" from="B0" to="B1" priority="-1">
        <lane id="B0B1_0" index="0" speed="13.89" length="100.00" shape="104.80,10.40 104.80,89.60"/>
        <lane id="B0B1_1" index="1" speed="13.89" length="100.00" shape="101.60,10.40 101.60,89.60"/>
    </edge>
    <edge id="B0C0" from="B0" to="C0" priority="-1">
        <lane id="B0C0_0" index="0" speed="13.89" length="100.00" shape="110.40,-4.80 193.60,-4.80"/>
        <lane id="B0C0_1" index="1" speed="13.89" length="100.00" shape="110.40,-1.60 193.60,-1.60"/>
    </edge>
    <edge id="B1A1" from="B1" to="A1" priority="-1">
        <lane id="B1A1_0" index="0" speed="13.89" length="100.00" shape="89.60,104.80 10.40,104.80"/>
        <lane id="B1A1_1" index="1" speed="13.89" length="100.00" shape="89.60,101.60 10.40,101.60"/>
    </edge>
    <edge id="B1B0" from="B1" to="B0" priority="-1">
        <lane id="B1B0_0" index="0" speed="13.89" length="100.00" shape="95.20,89.60 95.20,10.40"/>
        <lane id="B1B0_1" index="1" speed="13.89" length="100.00" shape="98.40,89.60 98.40,10.40"/>
    </edge>
    <edge id="B1B2" from="B1" to="B2" priority="-1">
        <lane id="B1B2_0" index="0" speed="13.89" length="100.00" shape="104.80,110.40 104.80,189.60"/>
        <lane id="B1B2_1" index="1" speed="13.89" length="100.00" shape="101.60,110.40 101.60,189.60"/>
    </edge>
    <edge id="B1C1" from="B1" to="C1" priority="-1">
        <lane id="B1C1_0" index="0" speed="13.89" length="100.00" shape="110.40,95.20 189.60,95.20"/>
        <lane id="B1C1_1" index="1" speed="13.89" length="100.00" shape="110.40,98.40 189.60,98.40"/>
    </edge>
    <edge id="B2A2" from="B2" to="A2" priority="-1">
        <lane id="B2A2_0" index="0" speed="13.89" length="100.00" shape="89.60,204.80 6.40,204.80"/>
        <lane id="B2A2_1" index="1" speed="13.89" length="100.00" shape="89.60,201.60 6.40,201.60"/>
    </edge>
    <edge id="B2B1" from="B2" to="B1" priority="-1">
        <lane id="B2B1_0" index="0" speed="13.89" length="100.00" shape="95.20,189.60 95.20,110.40"/>
        <lane id="B2B1_1" index="1" speed="13.89" length="100.00" shape="98.40,189.60 98.40,110.40"/>
    </edge>
    <edge id="B2C2" from="B2" to="C2" priority="-1">
        <lane id="B2C2_0" index="0" speed="13.89" length="100.00" shape="110.40,195.20 193.60,195.20"/>
        <lane id="B2C2_1" index="1" speed="13.89" length="100.00" shape="110.40,198.40 193.60,198.40"/>
    </edge>
    <edge id="C0B0" from="C0" to="B0" priority="-1">
        <lane id="C0B0_0" index="0" speed="13.89" length="100.00" shape="193.60,4.80 110.40,4.80"/>
        <lane id="C0B0_1" index="1" speed="13.89" length="100.00" shape="193.60,1.60 110.40,1.60"/>
    </edge>
    <edge id="C0C1" from="C0" to="C1" priority="-1">
        <lane id="C0C1_0" index="0" speed="13.89" length="100.00" shape="204.80,6.40 204.80,89.60"/>
        <lane id="C0C1_1" index="1" speed="13.89" length="100.00" shape="201.60,6.40 201.60,89.60"/>
    </edge>
    <edge id="C1B1" from="C1" to="B1" priority="-1">
        <lane id="C1B1_0" index="0" speed="13.89" length="100.00" shape="189.60,104.80 110.40,104.80"/>
        <lane id="C1B1_1" index="1" speed="13.89" length="100.00" shape="189.60,101.60 110.40,101.60"/>
    </edge>
    <edge id="C1C0" from="C1" to="C0" priority="-1">
        <lane id="C1C0_0" index="0" speed="13.89" length="100.00" shape="195.20,89.60 195.20,6.40"/>
        <lane id="C1C0_1" index="1" speed="13.89" length="100.00" shape="198.40,89.60 198.40,6.40"/>
    </edge>
    <edge id="C1C2" from="C1" to="C2" priority="-1">
        <lane id="C1C2_0" index="0" speed="13.89" length="100.00" shape="204.80,110.40 204.80,193.60"/>
        <lane id="C1C2_1" index="1" speed="13.89" length="100.00" shape="201.60,110.40 201.60,193.60"/>
    </edge>
    <edge id="C2B2" from="C2" to="B2" priority="-1">
        <lane id="C2B2_0" index="0" speed="13.89" length="100.00" shape="193.60,204.80 110.40,204.80"/>
        <lane id="C2B2_1" index="1" speed="13.89" length="100.00" shape="193.60,201.60 110.40,201.60"/>
    </edge>
    <edge id="C2C1" from="C2" to="C1" priority="-1">
        <lane id="C2C1_0" index="0" speed="13.89" length="100.00" shape="195.20,193.60 195.20,110.40"/>
        <lane id="C2C1_1" index="1" speed="13.89" length="100.00" shape="198.40,193.60 198.40,110.40"/>
    </edge>

    <junction id="A0" type="priority" x="0.00" y="0.00" incLanes="A1A0_0 A1A0_1 B0A0_0 B0A0_1" intLanes="" shape="-6.40,6.40 6.40,6.40 6.40,-6.40 2.49,-6.04 -0.71,-4.98 -3.20,-3.20 -4.98,-0.71 -6.04,2.49">
        <request index="0" response="0000" foes="0000"/>
        <request index="1" response="0000" foes="0000"/>
        <request index="2" response="0000" foes="0000"/>
        <request index="3" response="0000" foes="0000"/>
    </junction>
    <junction id="A1" type="priority" x="0.00" y="100.00" incLanes="A2A1_0 A2A1_1 B1A1_0 B1A1_1 A0A1_0 A0A1_1" intLanes="" shape="-6.40,110.40 6.40,110.40 6.84,108.18 7.40,107.40 8.18,106.84 9.18,106.51 10.40,106.40 10.40,93.60 8.18,93.16 7.40,92.60 6.84,91.82 6.51,90.82 6.40,89.60 -6.40,89.60">
        <request index="0"  response="00000000000" foes="10000100000"/>
        <request index="1"  response="00000000000" foes="10000100000"/>
        <request index="2"  response="01100000000" foes="01101100000"/>
        <request index="3"  response="01100000000" foes="01100000000"/>
        <request index="4"  response="01100000000" foes="01100000000"/>
        <request index="5"  response="01100000111" foes="11100000111"/>
        <request index="6"  response="00000000100" foes="00000000100"/>
        <request index="7"  response="00000000000" foes="00000000000"/>
        <request index="8"  response="00000000000" foes="00000111100"/>
        <request index="9"  response="00000000000" foes="00000111100"/>
        <request index="10" response="00000100011" foes="00000100011"/>
    </junction>
    <junction id="A2" type="priority" x="0.00" y="200.00" incLanes="B2A2_0 B2A2_1 A1A2_0 A1A2_1" intLanes="" shape="6.40,206.40 6.40,193.60 -6.40,193.60 -6.04,197.51 -4.98,200.71 -3.20,203.20 -0.71,204.98 2.49,206.04">
        <request index="0" response="0000" foes="0000"/>
        <request index="1" response="0000" foes="0000"/>
        <request index="2" response="0000" foes="0000"/>
        <request index="3" response="0000" foes="0000"/>
    </junction>
    <junction id="B0" type="priority" x="100.00" y="0.00" incLanes="B1B0_0 B1B0_1 C0B0_0 C0B0_1 A0B0_0 A0B0_1" intLanes="" shape="93.60,10.40 106.40,10.40 106.84,8.18 107.40,7.40 108.18,6.84 109.18,6.51 110.40,6.40 110.40,-6.40 89.60,-6.40 89.60,6.40 91.82,6.84 92.60,7.40 93.16,8.18 93.49,9.18">
        <request index="0"  response="00000110000" foes="00000110000"/>
        <request index="1"  response="01110110000" foes="01111110000"/>
        <request index="2"  response="01000000000" foes="01000000000"/>
        <request index="3"  response="00000000000" foes="00000000000"/>
        <request index="4"  response="00000000000" foes="11000000011"/>
        <request index="5"  response="00000000000" foes="11000000011"/>
        <request index="6"  response="00110000010" foes="00110000010"/>
        <request index="7"  response="00000000000" foes="00001000010"/>
        <request index="8"  response="00000000000" foes="00001000010"/>
        <request index="9"  response="00000110000" foes="00000110110"/>
        <request index="10" response="00000110000" foes="00000110000"/>
    </junction>
    <junction id="B1" type="priority" x="100.00" y="100.00" incLanes="B2B1_0 B2B1_1 C1B1_0 C1B1_1 B0B1_0 B0B1_1 A1B1_0 A1B1_1" intLanes="" shape="93.60,110.40 106.40,110.40 106.84,108.18 107.40,107.40 108.18,106.84 109.18,106.51 110.40,106.40 110.40,93.60 108.18,93.16 107.40,92.60 106.84,91.82 106.51,90.82 106.40,89.60 93.60,89.60 93.16,91.82 92.60,92.60 91.82,93.16 90.82,93.49 89.60,93.60 89.60,106.40 91.82,106.84 92.60,107.40 93.16,108.18 93.49,109.18">
        <request index="0"  response="00000000000000000000" foes="00000000000011000000"/>
        <request index="1"  response="00000000000000000000" foes="01111110000111000000"/>
        <request index="2"  response="00000000000000000000" foes="01111110000111000000"/>
        <request index="3"  response="00000001100000000000" foes="01110001101111000000"/>
        <request index="4"  response="01000001100000000000" foes="01000001100000000000"/>
        <request index="5"  response="00000001100000000000" foes="00000001100000000000"/>
        <request index="6"  response="00000011100000001111" foes="11000011100000001111"/>
        <request index="7"  response="00000011100000001111" foes="11000011100000001111"/>
        <request index="8"  response="00110011100000001110" foes="00110111100000001110"/>
        <request index="9"  response="00110000000000001000" foes="00110000000000001000"/>
        <request index="10" response="00000000000000000000" foes="00110000000000000000"/>
        <request index="11" response="00000000000000000000" foes="01110000000111111000"/>
        <request index="12" response="00000000000000000000" foes="01110000000111111000"/>
        <request index="13" response="00000000000000000110" foes="11110000000111000110"/>
        <request index="14" response="00000000000100000110" foes="00000000000100000110"/>
        <request index="15" response="00000000000000000110" foes="00000000000000000110"/>
        <request index="16" response="00000011110000001110" foes="00000011111100001110"/>
        <request index="17" response="00000011110000001110" foes="00000011111100001110"/>
        <request index="18" response="00000011100011001110" foes="00000011100011011110"/>
        <request index="19" response="00000010000011000000" foes="00000010000011000000"/>
    </junction>
    <junction id="B2" type="priority" x="100.00" y="200.00" incLanes="C2B2_0 C2B2_1 B1B2_0 B1B2_1 A2B2_0 A2B2_1" intLanes="" shape="110.40,206.40 110.40,193.60 108.18,193.16 107.40,192.60 106.84,191.82 106.51,190.82 106.40,189.60 93.60,189.60 93.16,191.82 92.60,192.60 91.82,193.16 90.82,193.49 89.60,193.60 89.60,206.40">
        <request index="0"  response="00000000000" foes="10000100000"/>
        <request index="1"  response="00000000000" foes="10000100000"/>
        <request index="2"  response="01100000000" foes="01101100000"/>
        <request index="3"  response="01100000000" foes="01100000000"/>
        <request index="4"  response="01100000000" foes="01100000000"/>
        <request index="5"  response="01100000111" foes="11100000111"/>
        <request index="6"  response="00000000100" foes="00000000100"/>
        <request index="7"  response="00000000000" foes="00000000000"/>
        <request index="8"  response="00000000000" foes="00000111100"/>
        <request index="9"  response="00000000000" foes="00000111100"/>
        <request index="10" response="00000100011" foes="00000100011"/>
    </junction>
    <junction id="C0" type="priority" x="200.00" y="0.00" incLanes="C1C0_0 C1C0_1 B0C0_0 B0C0_1" intLanes="" shape="193.60,6.40 206.40,6.40 206.04,2.49 204.98,-0.71 203.20,-3.20 200.71,-4.98 197.51,-6.04 193.60,-6.40">
        <request index="0" response="0000" foes="0000"/>
        <request index="1" response="0000" foes="0000"/>
        <request index="2" response="0000" foes="0000"/>
        <request index="3" response="0000" foes="0000"/>
    </junction>
    <junction id="C1" type="priority" x="200.00" y="100.00" incLanes="C2C1_0 C2C1_1 C0C1_0 C0C1_1 B1C1_0 B1C1_1" intLanes="" shape="193.60,110.40 206.40,110.40 206.40,89.60 193.60,89.60 193.16,91.82 192.60,92.60 191.82,93.16 190.82,93.49 189.60,93.60 189.60,106.40 191.82,106.84 192.60,107.40 193.16,108.18 193.49,109.18">
        <request index="0"  response="00000000000" foes="00000000000"/>
        <request index="1"  response="00000000000" foes="01111000000"/>
        <request index="2"  response="00000000000" foes="01111000000"/>
        <request index="3"  response="01000110000" foes="01000110000"/>
        <request index="4"  response="00000000000" foes="01000001000"/>
        <request index="5"  response="00000000000" foes="01000001000"/>
        <request index="6"  response="00000000110" foes="11000000110"/>
        <request index="7"  response="00000000110" foes="00000000110"/>
        <request index="8"  response="00000000110" foes="00000000110"/>
        <request index="9"  response="00001110110" foes="00001111110"/>
        <request index="10" response="00001000000" foes="00001000000"/>
    </junction>
    <junction id="C2" type="priority" x="200.00" y="200.00" incLanes="C1C2_0 C1C2_1 B2C2_0 B2C2_1" intLanes="" shape="206.40,193.60 193.60,193.60 193.60,206.40 197.51,206.04 200.71,204.98 203.20,203.20 204.98,200.71 206.04,197.51">
        <request index="0" response="0000" foes="0000"/>
        <request index="1" response="0000" foes="0000"/>
        <request index="2" response="0000" foes="0000"/>
        <request index="3" response="0000" foes="0000"/>
    </junction>

    <connection from="A0A1" to="A1B1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="A0A1" to="A1A2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A0A1" to="A1A2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="A0A1" to="A1A0" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="A0B0" to="B0C0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A0B0" to="B0C0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="A0B0" to="B0B1" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="A0B0" to="B0A0" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="A1A0" to="A0B0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from="A1A0" to="A0B0" fromLane="1" toLane="1" dir="l" state="M"/>
    <connection from="A1A2" to="A2B2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="A1A2" to="A2B2" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from="A1B1" to="B1B0" fromLane="0" toLane="0" dir="r" state="m"/>
    <connection from="A1B1" to="B1C1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from="A1B1" to="B1C1" fromLane="1" toLane="1" dir="s" state="m"/>
    <connection from="A1B1" to="B1B2" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="A1B1" to="B1A1" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="A2A1" to="A1A0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A2A1" to="A1A0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="A2A1" to="A1B1" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="A2A1" to="A1A2" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="A2B2" to="B2B1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="A2B2" to="B2C2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A2B2" to="B2C2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="A2B2" to="B2A2" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B0A0" to="A0A1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="B0A0" to="A0A1" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from="B0B1" to="B1C1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="B0B1" to="B1B2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B0B1" to="B1B2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="B0B1" to="B1A1" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="B0B1" to="B1B0" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B0C0" to="C0C1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from="B0C0" to="C0C1" fromLane="1" toLane="1" dir="l" state="M"/>
    <connection from="B1A1" to="A1A2" fromLane="0" toLane="0" dir="r" state="m"/>
    <connection from="B1A1" to="A1A0" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="B1A1" to="A1B1" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B1B0" to="B0A0" fromLane="0" toLane="0" dir="r" state="m"/>
    <connection from="B1B0" to="B0C0" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="B1B0" to="B0B1" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B1B2" to="B2C2" fromLane="0" toLane="0" dir="r" state="m"/>
    <connection from="B1B2" to="B2A2" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="B1B2" to="B2B1" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B1C1" to="C1C0" fromLane="0" toLane="0" dir="r" state="m"/>
    <connection from="B1C1" to="C1C2" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="B1C1" to="C1B1" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B2A2" to="A2A1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from="B2A2" to="A2A1" fromLane="1" toLane="1" dir="l" state="M"/>
    <connection from="B2B1" to="B1A1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="B2B1" to="B1B0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B2B1" to="B1B0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="B2B1" to="B1C1" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="B2B1" to="B1B2" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="B2C2" to="C2C1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="B2C2" to="C2C1" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from="C0B0" to="B0B1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="C0B0" to="B0A0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C0B0" to="B0A0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="C0B0" to="B0C0" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="C0C1" to="C1C2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C0C1" to="C1C2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="C0C1" to="C1B1" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="C0C1" to="C1C0" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="C1B1" to="B1B2" fromLane="0" toLane="0" dir="r" state="m"/>
    <connection from="C1B1" to="B1A1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from="C1B1" to="B1A1" fromLane="1" toLane="1" dir="s" state="m"/>
    <connection from="C1B1" to="B1B0" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="C1B1" to="B1C1" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="C1C0" to="C0B0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="C1C0" to="C0B0" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from="C1C2" to="C2B2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from="C1C2" to="C2B2" fromLane="1" toLane="1" dir="l" state="M"/>
    <connection from="C2B2" to="B2A2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C2B2" to="B2A2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="C2B2" to="B2B1" fromLane="1" toLane="1" dir="l" state="m"/>
    <connection from="C2B2" to="B2C2" fromLane="1" toLane="1" dir="t" state="m"/>
    <connection from="C2C1" to="C1B1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from="C2C1" to="C1C0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C2C1" to="C1C0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from="C2C1" to="C1C2" fromLane="1" toLane="1" dir="t" state="m"/>

</net>
