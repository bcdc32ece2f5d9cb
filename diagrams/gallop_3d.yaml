# Constant rotary gallop at 4.34 m/s (Table 1's speed) held 10 s (issue 13's target) on the free-floating
# 3-D robot with the 3-D stack, BEYOND THE PAPER (issue 13; robot table3_3d, controller !Stack3d: see
# paper_ramp_3d.yaml). Heading and lateral speed held at 0. Status (experiments/stack3d/README.md): falls.
description: constant rotary gallop, 4.34 m/s, free-floating 3-D robot, 3-D stack (beyond the paper)
profile: constant:4.34
duration: 10.0
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
