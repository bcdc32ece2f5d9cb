# drake-gait tune campaigns/tune_stack.yaml --out out/tune_stack --trials 100 --workers 2 --write-best out/stack_tuned.yaml
# One study of the locomotion stack's rates and gains (issue 12: "values ... from one reproducible study"), each
# trial scored as drake_gait.tune says (the lowest per-foot contact agreement over the runs; a fall scores
# 0.5 t_fall / duration, so a trial that falls anywhere ranks by how long it lasts). The battery: the paper ramp
# compressed to 14 s (walk to rotary gallop, the stack's hardest profile that fits), a walk (1.19 m/s) and a trot
# (2.69 m/s) held 14 s. The robustness campaigns (stack_robustness*.yaml: other profiles, frictions, masses,
# pushes) are not in it: they are where a point found here is checked.
scenario: ../diagrams/paper_ramp_stack.yaml
duration: 14.0
grid:
  profile: ["paper-ramp", "constant:1.19", "constant:2.69"]
space:
  controller.gains.stance_frequency: {low: 1.5, high: 6.0, log: true}
  controller.gains.swing_frequency: {low: 5.0, high: 14.0, log: true}
  controller.gains.damping_ratio: {low: 0.4, high: 1.0}
  controller.gains.touchdown_correction: {low: 0.0, high: 0.5}
  controller.gains.touchdown_reach: {low: 0.0, high: 0.03}
  controller.gains.reference_smoothing: {low: 0.05, high: 0.3, log: true}
  controller.gains.disturbance_filter: {low: 0.1, high: 1.0, log: true}
  controller.gains.mpc.f_max: {low: 300.0, high: 800.0}
  controller.gains.mpc.friction: {low: 0.3, high: 0.7}
  params.stance_stride: {low: 0.36, high: 0.52}
sampler: {kind: tpe, seed: 0}
