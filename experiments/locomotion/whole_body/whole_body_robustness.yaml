# drake-gait campaign experiments/locomotion/whole_body/whole_body_robustness.yaml --out out/whole_body_robustness
# The whole-body layer's ramp (beyond the paper; the comparison the locomotion stack is to replace) at friction
# 0.6, 0.8 and 1.0 (the plant's default, which the scenario keeps), with its gallop band's sweep 0.22 m (as
# searched) and 0.24 m: 6 runs. tests/test_locomotion_whole_body.py keeps the friction 0.8 ramp (no fall,
# agreement >= 0.92); the others left the suite for its 15 minutes: they are chaotic, last-bit numerics decide
# them. Measured 2026-12-23: friction 0.6 falls at 17.281 s (agreement 0.920); the 0.24 m sweep at friction 1.0
# agrees 0.912, at 0.6 0.915, at 0.8 0.924; the rest no fall, 0.926-0.927 (on session 6's machine none fell).
# Fall: |pitch| > 0.7 rad, the trunk below 0.22 m or a body other than a foot on the ground.
scenario: paper_ramp_whole_body.yaml
grid:
  plant.friction: [0.6, 0.8, 1.0]
  controller.bands.0.gains.sweep: [0.22, 0.24]
