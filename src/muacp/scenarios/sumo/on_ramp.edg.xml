<?xml version="1.0" encoding="UTF-8"?>
<!-- main_in: the highway before the ramp; ramp: the on-ramp; merge: the highway beside the
     ramp's acceleration lane (its lane 0, 250 m); main_out: the highway after it, a 800 m
     radius bend to the left between two straights. Lanes 3.5 m, 25 m/s (90 km/h). -->
<edges>
    <edge id="main_in" from="west" to="merge_start" numLanes="2" speed="25.0" width="3.5"/>
    <edge id="ramp" from="ramp_start" to="merge_start" numLanes="1" speed="22.0" width="3.5"
          shape="-300.0,-52.0 -200.0,-37.0 -120.0,-23.0 -60.0,-14.5 0.0,-7.0"/>
    <edge id="merge" from="merge_start" to="merge_end" numLanes="3" speed="25.0" width="3.5"/>
    <edge id="main_out" from="merge_end" to="east" numLanes="2" speed="25.0" width="3.5"
          shape="250.000,0.000 350.000,0.000 360.000,0.062 369.998,0.250 379.993,0.562 389.983,1.000 399.967,1.562 409.944,2.249 419.911,3.061 429.867,3.997 439.810,5.057 449.740,6.242 459.654,7.551 469.551,8.983 479.429,10.539 489.287,12.219 499.123,14.021 508.935,15.947 518.723,17.995 528.485,20.165 538.219,22.457 547.923,24.870 557.597,27.405 567.238,30.060 576.845,32.835 586.416,35.731 595.951,38.746 605.447,41.879 614.903,45.132 624.318,48.502 633.690,51.989 643.018,55.594 652.300,59.315 661.535,63.151 670.721,67.103 679.857,71.169 688.941,75.349 697.972,79.642 706.949,84.048 715.871,88.566 724.735,93.195 733.540,97.934 996.815,241.762"/>
</edges>
