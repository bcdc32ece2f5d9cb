# trot.yaml with the stance layer beyond the paper (see paper_ramp_balanced.yaml).
description: "constant trot, 2.69 m/s, stance layer (beyond the paper)"
profile: constant:2.69
duration: 8.0
generator: python
plant:
  base: planar
controller: !StanceLayer {}
