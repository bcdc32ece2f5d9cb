# drake-gait campaign campaigns/whole_body_robustness.yaml --out out/whole_body_robustness
# The whole-body layer's ramp (beyond the paper; the comparison the locomotion stack is to replace) at friction
# 0.6 and 0.8 and with its gallop band's sweep 0.22 (as searched) and 0.24 m: 4 runs. tests/test_locomotion_whole_body.py
# keeps the friction 0.8 run (no fall, agreement >= 0.92); the others are chaotic (last-bit numerics decide them:
# friction 0.6 fell at 17.281 s, the 0.24 m sweep agreed 0.912 on session 8's machine, neither on session 6's)
# and left the suite for its 15 minutes. Fall: |pitch| > 0.7 rad, the trunk below 0.22 m or a body other than a
# foot on the ground.
scenario: ../diagrams/paper_ramp_whole_body.yaml
grid:
  plant.friction: [0.6, 0.8]
  controller.bands.0.gains.sweep: [0.22, 0.24]
