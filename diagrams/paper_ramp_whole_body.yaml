# paper_ramp.yaml in the stance layer's whole-body torque mode (drake_gait.whole_body, beyond the
# paper). Below the gallop (commanded speed < stance_sweep_fast_from) the values are those of
# walk_whole_body.yaml / trot_whole_body.yaml; between stance_sweep_fast_from and _to (2.8 -> 3.2 m/s)
# every float moves linearly to its `gallop` value (PlantConfig.gallop), found by a random search on
# this ramp with the slow values fixed, each point scored through closed_loop.simulate, the report
# pipeline and the report pipeline at friction 0.8, as written here (4 significant digits);
# docs/locomotion.md, finding 18.
description: "paper ramp 0 -> 7.5 body lengths/s, planar base, whole-body torque mode (beyond the paper)"
profile: paper-ramp
duration: null
generator: python
plant:
  base: planar
  stance_layer: true
  controller: whole_body
  stance_hold_height: 0.2551
  stance_hold_pitch: 0.08169
  stance_hold_pitch_front: 0.08622
  stance_catch_up: 36.49
  stance_catch_up_stance: 2.638
  stance_min_force: 30.42
  stance_min_force_front: 25.36
  stance_ramp_in: 0.04516
  stance_ramp_out: 0.1349
  stance_kz: 3440
  stance_dz: 1018
  stance_kpitch: 999.7
  stance_dpitch: 435.9
  stance_ipitch: 3235
  stance_landing: 0.06513
  stance_landing_height: 0.01
  stance_clearance: 0.02461
  stance_height: 0.4453
  stance_sweep: 0.356
  stance_damp_height: 1
  stance_damp_pitch: 0.9868
  stance_sweep_fast: 0.22
  whole_body:
    kp_swing: 3197
    kd_swing: 12.39
    kp_stance: 1042
    kd_stance: 5
    kp_stance_front: 435.5
    kd_stance_front: 8.257
    swing_moment_ff: 0
    moment_weight: 1384
  gallop:
    whole_body.kp_swing: 2050
    whole_body.kd_swing: 33.54
    whole_body.kp_stance: 375.4
    whole_body.kd_stance: 27.33
    whole_body.kp_stance_front: 1837
    whole_body.kd_stance_front: 50.16
    whole_body.swing_moment_ff: 0.4171
    whole_body.moment_weight: 4305
    stance_hold_height: 0.1466
    stance_hold_pitch: 0.05062
    stance_hold_pitch_front: 0.1306
    stance_catch_up: 19.96
    stance_catch_up_stance: 6.478
    stance_min_force: 69.96
    stance_min_force_front: 35.51
    stance_ramp_in: 0.1042
    stance_ramp_out: 0.05766
    stance_kz: 8000
    stance_dz: 1200
    stance_kpitch: 1771
    stance_dpitch: 201.6
    stance_ipitch: 1.114e+04
    stance_landing: 0.0214
    stance_landing_height: 0.02718
    stance_clearance: 0.04417
    stance_height: 0.4544
    stance_damp_height: 0.888
    stance_damp_pitch: 0.9602
    stance_shift: 0.1107
meshcat:
  record: true
