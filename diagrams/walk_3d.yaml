# Constant walk at 1.19 m/s (Table 1's walk speed) on the free-floating 3-D robot with the 3-D stack, BEYOND
# THE PAPER (issue 13; robot table3_3d, controller !Stack3d: see paper_ramp_3d.yaml). Heading and lateral
# speed held at 0. Status (experiments/stack3d/README.md): no fall in the 8 s, 5.7 m, 0.8 % lateral drift.
description: constant walk, 1.19 m/s, free-floating 3-D robot, 3-D stack (beyond the paper)
profile: constant:1.19
duration: 8.0
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
