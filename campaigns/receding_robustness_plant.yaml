# drake-gait campaign campaigns/receding_robustness_plant.yaml --out out/receding_robustness_plant --workers 1
# Issue 12's robustness list, part 2, for the stack's receding window (paper_ramp_receding_stack.yaml, its one
# configuration, unchanged): the paper ramp as written (20 s; first, as it carries every target), compressed to
# 14 s and stretched to 30 s, each at friction 1.0 and 0.6 (6 runs; each plans its own profile first, then
# simulates at about 0.05x real time: 7-15 minutes a run). Compare with campaigns/dynamic_robustness_plant.yaml
# (the same plan without the window).
scenario: ../diagrams/paper_ramp_receding_stack.yaml
grid:
  duration: [20.0, 14.0, 30.0]
  plant.friction: [1.0, 0.6]
