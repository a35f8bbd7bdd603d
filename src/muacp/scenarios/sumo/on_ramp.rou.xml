<?xml version="1.0" encoding="UTF-8"?>
<!-- SUMO's demand on the bundled on-ramp (on_ramp.net.xml): 1400 veh/h on the highway and
     350 veh/h from the ramp, one in ten a truck. -->
<routes>
    <vType id="car" length="4.8" width="1.8" accel="2.6" decel="4.5" sigma="0.5" maxSpeed="30.0"/>
    <vType id="truck" vClass="truck" length="12.0" width="2.5" accel="1.3" decel="4.0" sigma="0.5" maxSpeed="24.0"/>
    <vTypeDistribution id="mix">
        <vType id="mix_car" length="4.8" width="1.8" accel="2.6" decel="4.5" sigma="0.5" maxSpeed="30.0" probability="0.9"/>
        <vType id="mix_truck" vClass="truck" length="12.0" width="2.5" accel="1.3" decel="4.0" sigma="0.5" maxSpeed="24.0" probability="0.1"/>
    </vTypeDistribution>
    <route id="highway" edges="main_in merge main_out"/>
    <route id="on_ramp" edges="ramp merge main_out"/>
    <flow id="highway" type="mix" route="highway" begin="0" end="3600" vehsPerHour="1400" departLane="best" departSpeed="max"/>
    <flow id="on_ramp" type="car" route="on_ramp" begin="0" end="3600" vehsPerHour="350" departLane="0" departSpeed="max"/>
</routes>
