# A constant trot at 2.69 m/s (4.48 body lengths/s) through the locomotion stack on the receding dynamic plan
# (issue 12; beyond the paper): the dynamic plan of the run (drake_gait/control/dynamic_plan.py), re-solved every
# 60 ms from the measured state over a 0.6 s window (drake_gait/control/receding.py: a whole-body nonlinear MPC),
# whose torques, with joint PDs about its motion, drive the robot. A simulation, not real time (1-5 s a window).
# Compare diagrams/trot.yaml (eq 27) and trot_stack.yaml (the stack on its kinematic plan).
#
# The one generator value beyond the paper, as in paper_ramp_receding_stack.yaml: eq (19)'s stance stride
# L = 0.28 m (campaigns/receding_stride.yaml; experiments/stack/README.md, "The stride the robot reaches").
# The plan's two choices beyond its defaults, as there: dynamic_plan.speed_reference 2.0 m/s and compliant_ground
# (experiments/stack/README.md, "The walk's speed" and "The plan on the compliant ground").
# The window's three values beyond its defaults: a window every 2nd knot (40 ms), and also at any knot where a foot
# the schedule puts down is more than 2 mm up (a landing that bounced), the swing joints' PD at 12 Hz
# (experiments/stack/README.md, "A window when a stance foot is up": the canter's left front foot 0.79 -> 0.86).
description: "constant trot, 2.69 m/s, through the locomotion stack on the receding dynamic plan, planar base"
profile: constant:2.69
duration: 8.0
generator: python
params:
  stance_stride: 0.28
plant:
  base: planar
controller: !Stack
  dynamic_plan: {enabled: true, speed_reference: 2.0, compliant_ground: true}
  receding: {enabled: true, lift_resolve: 0.002, swing_frequency: 12.0, every: 2}
meshcat:
  record: true
