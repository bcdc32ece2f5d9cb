# A constant trot at 2.69 m/s (4.48 body lengths/s) through the locomotion stack
# (issue 12; beyond the paper): the generator's references retargeted to the flat ground over the whole
# run (drake_gait/control/retarget.py), stance forces from a sagittal convex MPC along the retargeted
# body trajectory, every joint tracking the retargeted references with PD gains from the robot's own
# inertias (drake_gait/control/stack.py). Compare diagrams/trot.yaml (eq 27).
#
# The one value beyond the stack's defaults: eq (19)'s stance stride L (a generator parameter, not a
# change of equation). The paper's 0.66 m is more than Table 3's legs sweep (~0.48 m at the front);
# 0.48 m is the front feet's sweep (experiments/retarget/README.md, stride study). The paper-faithful
# scenario keeps 0.66 m.
description: "constant trot, 2.69 m/s, through the locomotion stack, planar base"
profile: constant:2.69
duration: 8.0
generator: python
params:
  stance_stride: 0.48
plant:
  base: planar
controller: !Stack {}
meshcat:
  record: true
