# paper_ramp.yaml with the stance layer beyond the paper (drake_gait.balance.StanceLayer): the
# paper's phases, stance/swing timing and paw angles, but every stance foot placed on the ground by
# inverse kinematics and swept backward at one rate, the load split by a height/pitch controller,
# the swing kept clear of the ground. experiments/locomotion/findings.md compares it with the paper-faithful run.
# The layer's defaults (its default speed band) shorten the sweep from 0.42 to 0.34 m between 2.8 and
# 3.2 m/s (finding 17): with it the ramp runs the whole 20 s without falling (a sensitive setting).
description: "paper ramp 0 -> 7.5 body lengths/s, planar base, stance layer (beyond the paper)"
profile: paper-ramp
duration: null
generator: python
plant:
  base: planar
controller: !StanceLayer {}
meshcat:
  record: true
