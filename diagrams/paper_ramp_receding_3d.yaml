# The paper's ramp (Figure 11: 0 -> 7.5 body lengths/s over 20 s) on the free-floating 3-D robot through the planar
# locomotion stack, BEYOND THE PAPER (issue 13): Table 3's robot with one ab/adduction joint per leg (robot
# table3_3d), its 12 sagittal joints driven by the stack of paper_ramp_receding_stack.yaml (the same dynamic plan
# and receding window, the same values: `sagittal` below is that file's `controller`) on the 3-D state projected
# onto the sagittal plane, its four ab/adduction joints by a frontal balance (the trunk's roll, heading and place
# over its stance feet held through the stance legs' hip roll; swing feet upright with Raibert's lateral step):
# drake_gait/control/sagittal3d.py. The generator stays sagittal, as the paper's is; heading and lateral speed
# are held at 0. Compare paper_ramp_3d.yaml (the centroidal 3-D stack). Status: experiments/stack3d/README.md,
# "The planar stack on the 3-D robot".
description: paper ramp 0 -> 7.5 body lengths/s, free-floating 3-D robot, the planar receding stack and a frontal balance (beyond the paper)
profile: paper-ramp
duration: null          # the ramp's own length, 20 s
generator: python
params:
  stance_stride: 0.28
robot: table3_3d
plant:
  base: free
controller: !Stack3d
  sagittal:
    dynamic_plan: {enabled: true, speed_reference: 2.0, compliant_ground: true}
    receding: {enabled: true, lift_resolve: 0.002, swing_frequency: 12.0, every: 2}
yaw_rate: 0.0
lateral_speed: 0.0
meshcat:
  record: true
