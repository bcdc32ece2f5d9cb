# drake-gait campaign campaigns/receding_stride.yaml --out out/receding_stride --workers 2
# The one study behind eq (19)'s stance stride L in the receding stack's scenarios (issue 12: "where the legs cannot
# reach eq 19's stride, the stack's scenarios set stance_stride to what this robot reaches"). On Table 3's legs the
# generator's stance sweeps the front feet 0.48 m relative to the shoulder at every speed and the hind feet 0.26 m
# (standing) to 0.56 m (4.34 m/s); the receding window on the ground at L = 0.48 carries the trunk at 0.45-0.81 of
# the command (the stride the robot reaches, 0.22-0.39 m). A shorter L runs the same joint sweep in a shorter stance
# (T_st = L / v). The paper ramp (20 s) at five strides, the window's configuration unchanged; each run plans its
# own profile first (12-17 minutes a run). experiments/stack/README.md ("The stride the robot reaches") has the
# numbers and the pick (0.28 m, in paper_ramp_receding_stack.yaml).
scenario: ../diagrams/paper_ramp_receding_stack.yaml
grid:
  params.stance_stride: [0.48, 0.40, 0.36, 0.32, 0.28]
