# The circle of turn_3d.yaml (1.5 m/s at a yaw rate of 0.5 rad/s, 12.6 s: a full turn) on the free-floating 3-D
# robot through the planar locomotion stack and the frontal balance of paper_ramp_receding_3d.yaml (the same
# controller, the same values), BEYOND THE PAPER (issue 13). The planar window plans the sagittal motion along the
# heading; the frontal balance turns the trunk (its heading hold follows the yaw-rate command integrated) and steps
# the swing feet ahead of the turn. Status: experiments/stack3d/README.md, "The planar stack on the 3-D robot".
description: circle, 1.5 m/s at 0.5 rad/s yaw rate, free-floating 3-D robot, the planar receding stack and a frontal balance (beyond the paper)
profile: constant:1.5
duration: 12.6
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
yaw_rate: 0.5
lateral_speed: 0.0
meshcat:
  record: true
