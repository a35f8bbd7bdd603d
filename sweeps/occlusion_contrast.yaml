# The paper's Fig. 2c/2d contrast on `occlusion_3` (the middle FV hides the LV from the top
# FV; V2V up 10 % of the time), per method over 50 seeded start jitters, with the two
# perceptions whose confidence says something about the error: the bundled lidar (rho from
# the returns seen) and the noise model with the coupled confidence (rho from range and the
# hidden fraction, errors scaled by 1 - rho, persisting about 1 s, or drawn afresh every
# step: correlation_time 0, the paper's literal reading); `cov` is the Kalman tracker with
# its covariance margin.
# `muacp experiment sweeps/occlusion_contrast.yaml --jobs 2`; docs/results/.
name: occlusion_contrast
scenarios: [occlusion_3]
methods: [muacp, tcm, sem, cov]
runs: 50
seed: 0
grid:
  perception:
    - {model: lidar, beams: 720, range: 60.0, range_noise: 0.03}
    - {model: noise, confidence_model: coupled, correlation_time: 1.0}
    - {model: noise, confidence_model: coupled, correlation_time: 0.0}
