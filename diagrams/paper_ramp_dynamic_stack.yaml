# The paper ramp (0 -> 7.5 body lengths/s, walk to rotary gallop, 20 s) through the locomotion stack on the dynamic
# retargeting (issue 12; beyond the paper): the kinematic plan of paper_ramp_stack.yaml is the start of a trajectory
# optimisation of the whole planar robot (drake_gait/control/dynamic_plan.py: its full dynamics, effort limits,
# friction 0.6, the generator's contact schedule, smooth stance forces, a swing floor and soft landings; about
# three minutes before the run), and the same stack (MPC stance forces, joint PDs) follows the optimised plan.
# docs/closed-loop.md says what it reaches; experiments/stack/README.md how its values were found.
#
# The one generator value beyond the paper, as in paper_ramp_stack.yaml: eq (19)'s stance stride L = 0.48 m.
description: "paper ramp through the locomotion stack on the dynamic retargeting (optimised plan), planar base"
profile: paper-ramp
duration: null          # the ramp's own length, 20 s
generator: python
params:
  stance_stride: 0.48
plant:
  base: planar
controller: !Stack
  dynamic_plan: {enabled: true}
meshcat:
  record: true
