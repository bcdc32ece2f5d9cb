# The stance layer in its whole-body torque mode (drake_gait.whole_body, beyond the paper): the
# generator's phases, stance/swing timing and paw angles as in the *_balanced scenarios, but the layer
# drives the actuation input instead of eq 27's PD: stiff joint PD in swing, soft in stance, and each
# stance foot's share of the height/pitch load split applied as joint torques (tau = -J^T f).
# The values below were found by tools/locomotion/tune_whole_body.py (random search on the lowest
# per-foot contact agreement of a constant walk and trot); docs/locomotion.md, finding 18.
description: "constant trot, 2.69 m/s, whole-body torque mode (beyond the paper)"
profile: constant:2.69
duration: 8.0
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
  stance_sweep_fast: 0.34
  whole_body:
    kp_swing: 3197
    kd_swing: 12.39
    kp_stance: 1042
    kd_stance: 5
    kp_stance_front: 435.5
    kd_stance_front: 8.257
    swing_moment_ff: 0
    moment_weight: 1384
