# drake-gait campaign campaigns/receding_3d.yaml --out out/acceptance/receding_3d --workers 2
# Issue 13's runs, part 1, on the free-floating 3-D robot through the planar receding stack and the frontal balance
# (diagrams/paper_ramp_receding_3d.yaml, its one configuration, unchanged): the paper ramp (20 s) and the ramp
# stretched to 30 s. About 0.03x real time (10-20 minutes a run on a quiet core, after a plan of 3-5 minutes).
# The other parts: receding_3d_profiles.yaml, _turn.yaml, _push.yaml.
scenario: ../diagrams/paper_ramp_receding_3d.yaml
grid:
  duration: [20.0, 30.0]
