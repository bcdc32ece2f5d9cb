# drake-gait campaign campaigns/stack_robustness_mass.yaml --out out/stack_robustness_mass
# Issue 12's robustness list for the locomotion stack (`controller: !Stack`, unchanged), part 3: the paper ramp
# with the trunk's mass -10 % and +10 % (a payload the controller's plan does not know).
scenario: ../diagrams/paper_ramp_stack.yaml
grid:
  plant.trunk_mass_scale: [0.9, 1.1]
