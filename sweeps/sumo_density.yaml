# lane_change_3 among SUMO traffic (`sim: sumo`, extra muacp[sumo]): 8 SUMO cars (Krauss /
# LC2013, speeds drawn from [10, 15] m/s), 6 ahead of the fleet and 2 behind, at three
# traffic densities set by `traffic.spacing` (the spacing ratio of the shared placement
# rule: 2 = sparse, 1 = highway-env's default, 0.5 = dense). Success, collisions, min gap
# (fleet and to traffic) and final time headway per method. docs/results/.
name: sumo_density
scenarios: [lane_change_3]
methods: [muacp, tcm, sem]
runs: 20
seed: 0
sim: sumo
grid:
  traffic.vehicles: [8]
  traffic.spacing: [2.0, 1.0, 0.5]
