# drake-gait campaign campaigns/stack_robustness_plant.yaml --out out/stack_robustness_plant
# Issue 12's robustness list for the locomotion stack (`controller: !Stack`, unchanged), part 2: the paper ramp
# compressed to 14 s, as written (20 s) and stretched to 30 s, each at friction 0.6 and 1.0 (6 runs). Part 3
# (trunk mass) and part 4 (pushes): campaigns/stack_robustness_mass.yaml, stack_robustness_push.yaml.
scenario: ../diagrams/paper_ramp_stack.yaml
grid:
  duration: [14.0, 20.0, 30.0]
  plant.friction: [0.6, 1.0]
