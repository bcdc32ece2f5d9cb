# drake-gait campaign campaigns/receding_3d_push.yaml --out out/acceptance/receding_3d_push --workers 2
# Issue 13's runs, part 4: a lateral push of -40 and +40 N for 0.2 s on the trunk mid-trot
# (diagrams/push_receding_3d.yaml: 2.69 m/s, the push at 4.0 s, 8 s; paper_ramp_receding_3d.yaml's controller and
# values). A trot held rather than the ramp's trot, so that the ramp's fall in the gallop does not hide the push's
# outcome (the planar campaign pushes 10.5 s into the ramp, which the planar stack finishes).
scenario: ../diagrams/push_receding_3d.yaml
grid:
  push.force_y: [-40.0, 40.0]
