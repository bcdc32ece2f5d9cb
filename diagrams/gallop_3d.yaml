# The gallop held, BEYOND THE PAPER (issue 13, after the fidelity issue's profile): 0 -> 4.34 m/s (Table 1's
# rotary gallop speed) in 10 s, then held 10 s, on the free-floating 3-D robot with the 3-D stack (robot
# table3_3d, controller !Stack3d: see paper_ramp_3d.yaml). Heading and lateral speed held at 0. (Started at
# 4.34 m/s from the first step, as gallop.yaml does on the planar base, the 3-D stack pitches over at 1.4 s.)
# Target: no fall. Status (experiments/stack3d/README.md): falls at 4.9 s (2.15 m/s commanded).
description: 0 -> 4.34 m/s in 10 s then held 10 s (gallop held), free-floating 3-D robot, 3-D stack (beyond the paper)
profile: ramp:0:4.34:10
duration: 20.0
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
