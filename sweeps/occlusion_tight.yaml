# occlusion_3 (lidar perception, 90 % of V2V messages lost) with the FVs started closer
# behind the LV (fv1 at x = 14 or 16 m, fv2 at 8 or 10 m; the LV at 20 m), so that they must
# sort themselves into their slots while partly hidden from each other, at horizons of 20
# and 30 steps. docs/results/.
name: occlusion_tight
scenarios: [occlusion_3]
methods: [muacp, tcm, sem]
runs: 10
seed: 0
grid:
  vehicles.1.x: [14.0, 16.0]
  vehicles.2.x: [8.0, 10.0]
  planner.horizon: [20, 30]
