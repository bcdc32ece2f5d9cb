# drake-gait campaign campaigns/dynamic_robustness_plant.yaml --out out/dynamic_robustness_plant
# Issue 12's robustness list, part 2, for the stack on the dynamic retargeting (paper_ramp_dynamic_stack.yaml, its one
# configuration, unchanged): the paper ramp compressed to 14 s, as written (20 s) and stretched to 30 s, each at
# friction 0.6 and 1.0 (6 runs; each plans its own profile first, 2-4 minutes). Compare with
# campaigns/stack_robustness_plant.yaml (the kinematic plan).
scenario: ../diagrams/paper_ramp_dynamic_stack.yaml
grid:
  duration: [14.0, 20.0, 30.0]
  plant.friction: [0.6, 1.0]
