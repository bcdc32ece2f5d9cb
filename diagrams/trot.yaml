# Constant trot at v_2 = 4.48 body lengths/s (2.69 m/s).
description: "constant trot, 2.69 m/s"
profile: constant:2.69
duration: 8.0
generator: python
plant:
  base: planar
