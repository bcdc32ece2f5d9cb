# paper_ramp.yaml in the stance layer's whole-body torque mode (drake_gait.whole_body, beyond the
# paper). Between stance_sweep_fast_from and _to (2.8 -> 3.2 m/s) every float moves linearly from its
# value here to its `gallop` value (PlantConfig.gallop). Half of every stance force comes from the
# stride plan (whole_body.plan: drake_gait.stride_plan, forces planned over the next 0.3 s on the
# generator's contact schedule), 0.71 over 0.5 s at the gallop (docs/locomotion.md, findings 21-22),
# where the hind feet take 0.14 of the sweeps' shift toward the COM (stance_shift_hind: a lone hind
# foot keeps its lever behind the COM, finding 22). The values: the gallop ones first from a search
# on this ramp with the slow values fixed (finding 18), then all from searches over the whole file
# (tools/locomotion/tune_whole_body.py --ramp: finding 20, then finding 21 with the plan's fields,
# 160 evaluations, seed 21), then the gallop ones alone (finding 22: `--only gallop --band-weight
# 0.1`, 100 evaluations, seed 81, from this file with gallop stance_shift_hind 0.75), each point
# scored through the report pipeline as written here (4 significant digits) and, when it beat the
# best, at friction 0.8; the point kept (that search's best, `--write YAML --pick 0`) also runs
# through closed_loop.simulate, friction 0.6 and a 0.24 m gallop sweep without a fall. The slow values
# started from walk_whole_body.yaml / trot_whole_body.yaml and now differ from them (findings 20-21).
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
  stance_hold_pitch: 0.221
  stance_hold_pitch_front: 0.0
  stance_catch_up: 36.53
  stance_catch_up_stance: 2.638
  stance_min_force: 30.41
  stance_min_force_front: 14.75
  stance_ramp_in: 0.02184
  stance_ramp_out: 0.1349
  stance_kz: 3440.0
  stance_dz: 641.9
  stance_kpitch: 525.8
  stance_dpitch: 600.0
  stance_ipitch: 4735.0
  stance_landing: 0.08443
  stance_landing_height: 0.01155
  stance_clearance: 0.02
  stance_height: 0.4484
  stance_sweep: 0.3128
  stance_damp_height: 1.0
  stance_damp_pitch: 1.0
  stance_sweep_fast: 0.22
  whole_body:
    kp_swing: 4416.0
    kd_swing: 31.01
    kp_stance: 1565.0
    kd_stance: 5.0
    kp_stance_front: 435.5
    kd_stance_front: 7.635
    swing_moment_ff: 0.01933
    moment_weight: 1730.0
    vertical_impedance: 0.6027
    traction_moment: 0.6989
    traction_limit: 0.4486
    plan: 0.5
    plan_horizon: 0.3
    plan_disturbance: 0.0
    plan_w_height: 874.8
    plan_w_pitch: 2000.0
    plan_w_vz: 45.53
    plan_w_rate: 12.27
    plan_r_fz: 0.0001
    plan_r_fx: 0.0006027
    plan_friction: 0.3301
    plan_w_reach: 0.0
    paw_fold: 0.0
  gallop:
    whole_body.kp_swing: 4111.0
    whole_body.kd_swing: 44.41
    whole_body.kp_stance: 366.0
    whole_body.kd_stance: 12.25
    whole_body.kp_stance_front: 1620.0
    whole_body.kd_stance_front: 60.0
    whole_body.swing_moment_ff: 0.09338
    whole_body.moment_weight: 359.3
    stance_hold_height: 0.182
    stance_hold_pitch: 0.0
    stance_hold_pitch_front: 0.0
    stance_catch_up: 7.844
    stance_catch_up_stance: 3.887
    stance_min_force: 79.76
    stance_min_force_front: 86.24
    stance_ramp_in: 0.15
    stance_ramp_out: 0.08399
    stance_kz: 1815.0
    stance_dz: 540.6
    stance_kpitch: 1663.0
    stance_dpitch: 136.2
    stance_ipitch: 14140.0
    stance_landing: 0.0
    stance_landing_height: 0.02382
    stance_clearance: 0.03722
    stance_height: 0.438
    stance_damp_height: 1.0
    stance_damp_pitch: 1.0
    stance_shift: 0.1288
    whole_body.vertical_impedance: 0.9171
    whole_body.traction_moment: 0.0
    whole_body.traction_limit: 0.3226
    whole_body.plan: 0.7104
    whole_body.plan_horizon: 0.5
    whole_body.plan_w_height: 2089.0
    whole_body.plan_w_pitch: 1200.0
    whole_body.plan_w_vz: 67.89
    whole_body.plan_w_rate: 27.26
    whole_body.plan_r_fx: 0.0006011
    whole_body.plan_friction: 0.479
    whole_body.plan_disturbance: 0.8542
    whole_body.plan_r_fz: 9.051e-05
    stance_shift_hind: 0.1413
    stance_pitch: -0.009011
  stance_shift: 0.0
  stance_shift_hind: 1.0
  stance_pitch: 0.0
meshcat:
  record: true
