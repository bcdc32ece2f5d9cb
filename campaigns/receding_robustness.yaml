# drake-gait campaign campaigns/receding_robustness.yaml --out out/receding_robustness --workers 2
# Issue 12's robustness list, part 1, for the stack's receding window (paper_ramp_receding_stack.yaml, its one
# configuration, unchanged): the profiles; each run plans its own profile first (3-5 minutes), then simulates at
# about 0.03x real time (15-25 minutes a run). 30 s runs: the gallop held (0 -> 4.34 m/s in 10 s, then 20 s), the
# canter held (0 -> 3.2 m/s in 10 s), a jump 0 -> 3 m/s at 1 s (the generator's speed smoother is off: the plan and
# the window follow the step as it comes), 0 -> 4.5 m/s over 15 s and back to 0 over 15 s; plus three seeded smooth
# random profiles (accelerations up to 1.5 m/s^2, stops) of 20 s. The same runs as campaigns/dynamic_robustness.yaml
# (the dynamic plan without the window). The other parts: receding_robustness_plant.yaml, _mass.yaml, _push.yaml.
scenario: ../diagrams/paper_ramp_receding_stack.yaml
duration: 30.0
grid:
  profile: ["ramp:0:4.34:10", "ramp:0:3.2:10", "step:0:3:1", "csv:../campaigns/profiles/up_down_4p5.csv"]
random:
  samples: 3
  seed: 12
  profile: {kind: smooth, max_speed: 4.5, max_accel: 1.5, duration: 20}
