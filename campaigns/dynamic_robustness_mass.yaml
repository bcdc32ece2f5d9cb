# drake-gait campaign campaigns/dynamic_robustness_mass.yaml --out out/dynamic_robustness_mass
# Issue 12's robustness list, part 3, for the stack on the dynamic retargeting (paper_ramp_dynamic_stack.yaml, unchanged):
# the trunk 10 % lighter and heavier than the plan knows (2 runs). Compare with campaigns/stack_robustness_mass.yaml.
scenario: ../diagrams/paper_ramp_dynamic_stack.yaml
grid:
  plant.trunk_mass_scale: [0.9, 1.1]
