# A lateral push, BEYOND THE PAPER (issue 13): +40 N to the left on the trunk for 0.2 s (2.0-2.2 s) while the
# free-floating 3-D robot goes 1.5 m/s straight with the 3-D stack (robot table3_3d, controller !Stack3d: see
# paper_ramp_3d.yaml). Issue 13's target: a 0.2 s push of +-40 N mid-trot, no fall; the push to the right is
# `--set push.force_y=-40`. The speed is turn_3d.yaml's (issue 13's "trot at 1.5 m/s"; the paper's gait
# likelihoods there are the walk's): at trot_3d.yaml's 2.69 m/s the stack falls at 3.2 s unpushed. Status
# (experiments/stack3d/README.md): not met; both pushes fall (+40 N at 2.7 s, -40 N at 3.9 s), and so does
# this run unpushed (3.6 s).
description: lateral push +40 N for 0.2 s at 1.5 m/s, free-floating 3-D robot, 3-D stack (beyond the paper)
profile: constant:1.5
duration: 4.0
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
push:
  start: 2.0
  duration: 0.2
  force_y: 40.0
