# drake-gait campaign campaigns/receding_robustness_mass.yaml --out out/receding_robustness_mass --workers 2
# Issue 12's robustness list, part 3, for the stack's receding window (paper_ramp_receding_stack.yaml, unchanged):
# the paper ramp with the trunk 10 % lighter and heavier than the plan and the window know (2 runs, 12-17 minutes
# each). Compare with campaigns/dynamic_robustness_mass.yaml.
scenario: ../diagrams/paper_ramp_receding_stack.yaml
grid:
  plant.trunk_mass_scale: [0.9, 1.1]
