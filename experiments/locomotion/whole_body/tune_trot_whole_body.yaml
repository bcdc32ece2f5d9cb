# drake-gait tune experiments/locomotion/whole_body/tune_trot_whole_body.yaml --out out/tune_trot --trials 100 --write-best trot_tuned.yaml
# The whole-body torque mode's stance gains, each trial scored by the lowest per-foot contact agreement
# (a fall: 0.5 t_fall / duration) over a walk and a trot at two frictions.
scenario: trot_whole_body.yaml
duration: 4.0
grid:
  profile: ["constant:1.19", "constant:2.69"]
  plant.friction: [0.8, 1.0]
space:
  controller.joints.kp_stance: {low: 200, high: 5000, log: true}
  controller.joints.kd_stance: {low: 5, high: 80, log: true}
  controller.joints.kp_swing: {low: 1000, high: 8000, log: true}
  controller.gains.sweep: {low: 0.30, high: 0.44}
  controller.gains.hold_pitch: {low: 0.0, high: 0.8}
sampler: {kind: tpe, seed: 0}
