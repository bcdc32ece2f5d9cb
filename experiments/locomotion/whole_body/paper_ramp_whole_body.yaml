# paper_ramp.yaml in the stance layer's whole-body torque mode (drake_gait.whole_body, beyond the
# paper). Between the band's start and full speeds (2.8 -> 3.2 m/s) every value moves linearly from
# its value in `gains`/`joints` to the band's (a value the band leaves out stays). Half of every stance
# force comes from the stride plan (joints.plan: drake_gait.stride_plan, forces planned over the next
# 0.3 s on the generator's contact schedule), 0.71 over 0.5 s at the gallop (findings 21-22),
# where the hind feet take 0.14 of the sweeps' shift toward the COM (gains.shift_hind: a lone hind
# foot keeps its lever behind the COM, finding 22). The values: the gallop ones first from a search
# on this ramp with the slow values fixed (finding 18), then all from searches over the whole file
# (tools/locomotion/tune_whole_body.py --ramp: finding 20, then finding 21 with the plan's fields,
# 160 evaluations, seed 21), then the gallop ones alone (finding 22: `--only gallop --band-weight
# 0.1`, 100 evaluations, seed 81, from this file with the band's shift_hind 0.75), each point
# scored through the report pipeline as written here (4 significant digits) and, when it beat the
# best, at friction 0.8; the point kept (that search's best, `--write YAML --pick 0`) also runs
# through closed_loop.simulate, friction 0.6 and a 0.24 m gallop sweep without a fall. The slow values
# started from walk_whole_body.yaml / trot_whole_body.yaml and now differ from them (findings 20-21).
# (Values equal to the dataclasses' defaults, or a band value equal to the base one, are left out.)
description: paper ramp 0 -> 7.5 body lengths/s, planar base, whole-body torque mode
  (beyond the paper)
profile: paper-ramp
duration: null
generator: python
plant:
  base: planar
controller: !WholeBody
  gains:
    hold_height: 0.2551
    hold_pitch: 0.221
    hold_pitch_front: 0.0
    catch_up: 36.53
    catch_up_stance: 2.638
    min_force: 30.41
    min_force_front: 14.75
    ramp_in: 0.02184
    ramp_out: 0.1349
    kz: 3440.0
    dz: 641.9
    kpitch: 525.8
    dpitch: 600.0
    ipitch: 4735.0
    landing: 0.08443
    landing_height: 0.01155
    clearance: 0.02
    height: 0.4484
    sweep: 0.3128
  joints:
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
    plan_w_height: 874.8
    plan_w_vz: 45.53
    plan_w_rate: 12.27
    plan_r_fx: 0.0006027
    plan_friction: 0.3301
  bands:
  - gains:
      sweep: 0.22
      hold_height: 0.182
      hold_pitch: 0.0
      catch_up: 7.844
      catch_up_stance: 3.887
      min_force: 79.76
      min_force_front: 86.24
      ramp_in: 0.15
      ramp_out: 0.08399
      kz: 1815.0
      dz: 540.6
      kpitch: 1663.0
      dpitch: 136.2
      ipitch: 14140.0
      landing: 0.0
      landing_height: 0.02382
      clearance: 0.03722
      height: 0.438
      shift: 0.1288
      shift_hind: 0.1413
      pitch: -0.009011
    joints:
      kp_swing: 4111.0
      kd_swing: 44.41
      kp_stance: 366.0
      kd_stance: 12.25
      kp_stance_front: 1620.0
      kd_stance_front: 60.0
      swing_moment_ff: 0.09338
      moment_weight: 359.3
      vertical_impedance: 0.9171
      traction_moment: 0.0
      traction_limit: 0.3226
      plan: 0.7104
      plan_horizon: 0.5
      plan_w_height: 2089.0
      plan_w_pitch: 1200.0
      plan_w_vz: 67.89
      plan_w_rate: 27.26
      plan_r_fx: 0.0006011
      plan_friction: 0.479
      plan_disturbance: 0.8542
      plan_r_fz: 9.051e-05
meshcat:
  record: true
