# paper_ramp.yaml in the stance layer's whole-body torque mode (drake_gait.whole_body, beyond the
# paper). Between stance_sweep_fast_from and _to (2.8 -> 3.2 m/s) every float moves linearly from its
# value here to its `gallop` value (PlantConfig.gallop). The gallop values came from a random search
# on this ramp with the slow values fixed (docs/locomotion.md, finding 18); then every value, slow and
# gallop, from a search over the whole file (tools/locomotion/tune_whole_body.py --ramp, finding 20),
# each point scored through the report pipeline as written here (4 significant digits) and, when it
# beat the best, at friction 0.8; the point kept also runs through closed_loop.simulate, friction 0.6
# and a 0.24 m gallop sweep without a fall. The slow values started from walk_whole_body.yaml /
# trot_whole_body.yaml and now differ from them (vertical_impedance, traction_moment: finding 20).
description: paper ramp 0 -> 7.5 body lengths/s, planar base, whole-body torque mode
  (beyond the paper)
profile: paper-ramp
duration: null
generator: python
plant:
  base: planar
  stance_layer: true
  controller: whole_body
  stance_hold_height: 0.2551
  stance_hold_pitch: 0.08169
  stance_hold_pitch_front: 0.0
  stance_catch_up: 36.49
  stance_catch_up_stance: 2.638
  stance_min_force: 30.42
  stance_min_force_front: 14.75
  stance_ramp_in: 0.02
  stance_ramp_out: 0.1349
  stance_kz: 3440.0
  stance_dz: 675.8
  stance_kpitch: 999.7
  stance_dpitch: 435.9
  stance_ipitch: 3235.0
  stance_landing: 0.08443
  stance_landing_height: 0.01
  stance_clearance: 0.02271
  stance_height: 0.4484
  stance_sweep: 0.356
  stance_damp_height: 1.0
  stance_damp_pitch: 0.9868
  stance_sweep_fast: 0.22
  whole_body:
    kp_swing: 4416.0
    kd_swing: 10.87
    kp_stance: 1591.0
    kd_stance: 5.0
    kp_stance_front: 435.5
    kd_stance_front: 8.257
    swing_moment_ff: 0.0
    moment_weight: 1384.0
    vertical_impedance: 0.8236
    traction_moment: 0.0997
    traction_limit: 0.4486
  gallop:
    whole_body.kp_swing: 2050.0
    whole_body.kd_swing: 33.54
    whole_body.kp_stance: 375.4
    whole_body.kd_stance: 27.33
    whole_body.kp_stance_front: 1837.0
    whole_body.kd_stance_front: 50.16
    whole_body.swing_moment_ff: 0.4968
    whole_body.moment_weight: 4305.0
    stance_hold_height: 0.07754
    stance_hold_pitch: 0.0
    stance_hold_pitch_front: 0.1306
    stance_catch_up: 14.25
    stance_catch_up_stance: 5.904
    stance_min_force: 69.96
    stance_min_force_front: 35.51
    stance_ramp_in: 0.0944
    stance_ramp_out: 0.05766
    stance_kz: 8000.0
    stance_dz: 1200.0
    stance_kpitch: 1771.0
    stance_dpitch: 161.3
    stance_ipitch: 14080.0
    stance_landing: 0.0214
    stance_landing_height: 0.01914
    stance_clearance: 0.04462
    stance_height: 0.4544
    stance_damp_height: 0.888
    stance_damp_pitch: 1.0
    stance_shift: 0.1288
    whole_body.vertical_impedance: 1.0
    whole_body.traction_moment: 0.0
    whole_body.traction_limit: 0.3539
  stance_shift: 0.0
meshcat:
  record: true
