# drake-gait campaign campaigns/receding_3d_turn.yaml --out out/acceptance/receding_3d_turn --workers 2
# Issue 13's runs, part 5: the circle (diagrams/turn_receding_3d.yaml: 1.5 m/s at a yaw rate of 0.5 rad/s, 12.6 s,
# paper_ramp_receding_3d.yaml's controller and values) turning left and right.
scenario: ../diagrams/turn_receding_3d.yaml
grid:
  yaw_rate: [0.5, -0.5]
