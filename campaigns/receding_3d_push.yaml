# drake-gait campaign campaigns/receding_3d_push.yaml --out out/acceptance/receding_3d_push --workers 2
# Issue 13's runs, part 4 (paper_ramp_receding_3d.yaml's configuration, unchanged): a lateral push of -40 and +40 N
# for 0.2 s on the trunk mid-trot (10.5 s into the paper ramp, as the planar campaign's push), the whole ramp
# (20 s; a duration would stretch it).
scenario: ../diagrams/paper_ramp_receding_3d.yaml
grid:
  push.start: [10.5]
  push.duration: [0.2]
  push.force_y: [-40.0, 40.0]
