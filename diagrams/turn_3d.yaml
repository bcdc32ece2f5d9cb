# A circle, BEYOND THE PAPER (issue 13): 1.5 m/s forward with a commanded yaw rate of 0.5 rad/s (radius 3 m,
# one turn in 12.6 s) on the free-floating 3-D robot with the 3-D stack (robot table3_3d, controller !Stack3d:
# see paper_ramp_3d.yaml). The generator stays sagittal: the yaw rate is the stack's input (the MPC's
# heading reference and the hips' Raibert footholds), not the generator's. Issue 13 calls this "trot at
# 1.5 m/s"; the paper's gait likelihoods at 1.5 m/s are the walk's (0.99). Target: the measured yaw rate
# within 15 % of 0.5 rad/s after the first 2 s, no fall. Status (experiments/stack3d/README.md): met (0.544
# rad/s, the full circle without a fall; tests/test_3d_runs.py).
description: circle, 1.5 m/s at 0.5 rad/s yaw rate, free-floating 3-D robot, 3-D stack (beyond the paper)
profile: constant:1.5
duration: 12.6
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
yaw_rate: 0.5
