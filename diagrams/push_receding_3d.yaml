# A lateral push mid-trot, BEYOND THE PAPER (issue 13): +40 N to the left on the trunk for 0.2 s (4.0-4.2 s) while
# the free-floating 3-D robot trots at 2.69 m/s (the paper's trot: 1.5 m/s is its walk, mostly single supports)
# through paper_ramp_receding_3d.yaml's controller (the planar receding stack and the frontal balance, the same
# values). The push to the right is `--set push.force_y=-40`; campaigns/receding_3d_push.yaml runs both.
description: lateral push +40 N for 0.2 s mid-trot (2.69 m/s), free-floating 3-D robot, the planar receding stack and a frontal balance (beyond the paper)
profile: constant:2.69
duration: 8.0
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
push:
  start: 4.0
  duration: 0.2
  force_y: 40.0
meshcat:
  record: true
