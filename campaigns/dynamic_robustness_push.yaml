# drake-gait campaign campaigns/dynamic_robustness_push.yaml --out out/dynamic_robustness_push
# Issue 12's robustness list for the stack on the dynamic retargeting (unchanged), part 4: a 0.2 s
# horizontal push of -40 and +40 N on the trunk mid-trot (10.5 s: the paper ramp's trot band is 9.1-12.0 s by
# the generator's dominant gait) and mid-gallop (15 s: transverse gallop, 13.8-16.0 s).
scenario: ../diagrams/paper_ramp_dynamic_stack.yaml
grid:
  push.start: [10.5, 15.0]
  push.duration: [0.2]
  push.force_x: [-40.0, 40.0]
