# drake-gait campaign campaigns/dynamic_robustness.yaml --out out/dynamic_robustness
# Issue 12's robustness list for the stack on the dynamic retargeting (paper_ramp_dynamic_stack.yaml, unchanged),
# part 1: the profiles; each run plans its own profile first (3-5 minutes). 30 s runs: the gallop held (0 -> 4.34
# m/s in 10 s, then 20 s), the canter held (0 -> 3.2 m/s in 10 s), a jump 0 -> 3 m/s at 1 s (the generator's speed
# smoother is off: the plan and the stack follow the step as it comes), 0 -> 4.5 m/s over 15 s and back to 0 over
# 15 s; plus three seeded smooth random profiles (accelerations up to 1.5 m/s^2, stops) of 20 s. The other parts:
# campaigns/dynamic_robustness_plant.yaml, _mass.yaml, _push.yaml. Compare with campaigns/stack_robustness.yaml.
scenario: ../diagrams/paper_ramp_dynamic_stack.yaml
duration: 30.0
grid:
  profile: ["ramp:0:4.34:10", "ramp:0:3.2:10", "step:0:3:1", "csv:../campaigns/profiles/up_down_4p5.csv"]
random:
  samples: 3
  seed: 12
  profile: {kind: smooth, max_speed: 4.5, max_accel: 1.5, duration: 20}
