# Constant trot at 2.69 m/s (Table 1's trot speed) on the free-floating 3-D robot with the 3-D stack, BEYOND
# THE PAPER (issue 13; robot table3_3d, controller !Stack3d: see paper_ramp_3d.yaml). Heading and lateral
# speed held at 0. Status (experiments/stack3d/README.md): it rolls over at 3.2 s (the trot flies).
description: constant trot, 2.69 m/s, free-floating 3-D robot, 3-D stack (beyond the paper)
profile: constant:2.69
duration: 8.0
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
