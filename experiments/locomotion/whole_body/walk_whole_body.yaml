# The stance layer in its whole-body torque mode (drake_gait.whole_body, beyond the paper): the
# generator's phases, stance/swing timing and paw angles as in the *_balanced scenarios, but the layer
# drives the actuation input instead of eq 27's PD: stiff joint PD in swing, soft in stance, and each
# stance foot's share of the height/pitch load split applied as joint torques (tau = -J^T f).
# The values below were found by tools/locomotion/tune_whole_body.py (since replaced by `drake-gait tune`; random search on the lowest
# per-foot contact agreement of a constant walk and trot); experiments/locomotion/findings.md, finding 18.
description: "constant walk, 1.19 m/s, whole-body torque mode (beyond the paper)"
profile: constant:1.19
duration: 8.0
generator: python
plant:
  base: planar
controller: !WholeBody
  gains:
    hold_height: 0.2551
    hold_pitch: 0.08169
    hold_pitch_front: 0.08622
    catch_up: 36.49
    catch_up_stance: 2.638
    min_force: 30.42
    min_force_front: 25.36
    ramp_in: 0.04516
    ramp_out: 0.1349
    kz: 3440
    dz: 1018
    kpitch: 999.7
    dpitch: 435.9
    ipitch: 3235
    landing: 0.06513
    landing_height: 0.01
    clearance: 0.02461
    height: 0.4453
    sweep: 0.356
    damp_pitch: 0.9868
  joints:
    kp_swing: 3197
    kd_swing: 12.39
    kp_stance: 1042
    kd_stance: 5
    kp_stance_front: 435.5
    kd_stance_front: 8.257
    moment_weight: 1384
