# drake-gait campaign campaigns/receding_robustness_push.yaml --out out/receding_robustness_push --workers 1
# Issue 12's robustness list, part 4, for the stack's receding window (unchanged): a 0.2 s horizontal push of -40
# and +40 N on the trunk mid-trot (10.5 s) and mid-gallop (15 s) of the paper ramp (4 runs, about 12 minutes each).
scenario: ../diagrams/paper_ramp_receding_stack.yaml
grid:
  push.start: [10.5, 15.0]
  push.duration: [0.2]
  push.force_x: [-40.0, 40.0]
