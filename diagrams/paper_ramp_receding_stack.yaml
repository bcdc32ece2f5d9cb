# The paper ramp (0 -> 7.5 body lengths/s, walk to rotary gallop, 20 s) through the locomotion stack on the dynamic
# retargeting re-solved as the run goes (issue 12; beyond the paper): the dynamic plan (as paper_ramp_dynamic_stack.yaml
# makes it, here at the stride below; about three minutes before the run), then every 60 ms a 0.6 s window of the same
# problem solved from the measured state (drake_gait/control/receding.py: a whole-body nonlinear MPC), whose
# torques, with joint PDs about its motion, drive the robot. A simulation, not real time: 1-5 s per window.
# docs/closed-loop.md says what it reaches; experiments/stack/README.md how its values were found.
#
# The one generator value beyond the paper: eq (19)'s stance stride L = 0.28 m, from one study at 0.48, 0.40, 0.36,
# 0.32 and 0.28 m (campaigns/receding_stride.yaml; experiments/stack/README.md, "The stride the robot reaches"). The
# kinematic stack (paper_ramp_stack.yaml) keeps 0.48 m, the paper-faithful file the paper's 0.66 m.
# The plan's two choices beyond its defaults: below 2.0 m/s the window weighs the speed error relative to the
# command (dynamic_plan.speed_reference; experiments/stack/README.md, "The walk's speed": the walk band 0.62 -> 0.83
# of it), and its ground is the plant's compliant one, each foot down at its load's deflection (compliant_ground; the
# stiffness is the plant's, closed_loop.ground_stiffness; "The plan on the compliant ground": joints 0.160 -> 0.144).
# The window's three values beyond its defaults: a window every 2nd knot (40 ms), and also at any knot where a foot
# the schedule puts down is more than 2 mm up (a landing that bounced), the swing joints' PD at 12 Hz
# (experiments/stack/README.md, "A window when a stance foot is up": the canter's left front foot 0.79 -> 0.86).
description: "paper ramp through the locomotion stack on the receding dynamic plan (whole-body MPC), planar base"
profile: paper-ramp
duration: null          # the ramp's own length, 20 s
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
