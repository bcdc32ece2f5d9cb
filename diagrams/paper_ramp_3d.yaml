# The paper's ramp (Figure 11: 0 -> 7.5 body lengths/s over 20 s) on the free-floating 3-D robot, BEYOND THE
# PAPER (issue 13): Table 3's robot with one ab/adduction joint per leg (robot table3_3d, models/quadruped_3d.sdf),
# driven by the 3-D stack (controller !Stack3d: the generator's contact schedule and sagittal references
# through a centroidal convex MPC, stance torques -J^T f, Raibert footholds and ab/adduction for lateral
# balance; drake_gait/control/stack3d.py). The generator stays sagittal, as the paper's is; heading and
# lateral speed are held at 0. `make report` runs it beside paper_ramp.yaml and paper_ramp_whole_body.yaml.
# Status (experiments/stack3d/README.md): it falls at 9.8 s (2.2 m/s commanded, the walk band's end).
description: paper ramp 0 -> 7.5 body lengths/s, free-floating 3-D robot, 3-D stack (beyond the paper)
profile: paper-ramp
duration: null
generator: python
robot: table3_3d
plant:
  base: free
controller: !Stack3d {}
yaw_rate: 0.0
lateral_speed: 0.0
