# walk.yaml with the stance layer beyond the paper (see paper_ramp_balanced.yaml).
description: "constant walk, 1.19 m/s, stance layer (beyond the paper)"
profile: constant:1.19
duration: 8.0
generator: python
plant:
  base: planar
controller: !StanceLayer {}
