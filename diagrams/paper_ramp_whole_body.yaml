# paper_ramp.yaml in the stance layer's whole-body torque mode (drake_gait.whole_body, beyond the
# paper). Below the gallop (commanded speed < stance_sweep_fast_from) the values are those of
# walk_whole_body.yaml / trot_whole_body.yaml; between stance_sweep_fast_from and _to (2.8 -> 3.2 m/s)
# every float moves linearly to its `gallop` value (PlantConfig.gallop), found by a random search on
# this ramp with the slow values fixed, scored through both closed_loop.simulate and the report
# pipeline (docs/locomotion.md, finding 18).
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
    whole_body.kp_swing: 1378
    whole_body.kd_swing: 32.54
    whole_body.kp_stance: 200
    whole_body.kd_stance: 24.41
    whole_body.kp_stance_front: 755.4
    whole_body.kd_stance_front: 44.04
    whole_body.swing_moment_ff: 0.4202
    whole_body.moment_weight: 4305
    stance_hold_height: 0.2266
    stance_hold_pitch: 0.01985
    stance_hold_pitch_front: 0.1664
    stance_catch_up: 19.96
    stance_catch_up_stance: 7.119
    stance_min_force: 62.72
    stance_min_force_front: 27.89
    stance_ramp_in: 0.08451
    stance_ramp_out: 0.06372
    stance_kz: 8000
    stance_dz: 1169
    stance_kpitch: 1436
    stance_dpitch: 187.4
    stance_ipitch: 1.114e+04
    stance_landing: 0.02248
    stance_landing_height: 0.02718
    stance_clearance: 0.04615
    stance_height: 0.46
    stance_damp_height: 0.8857
    stance_damp_pitch: 0.9602
    stance_shift: 0.1175
meshcat:
  record: true
