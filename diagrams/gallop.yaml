# Constant rotary gallop at v_5 = 7.23 body lengths/s (4.34 m/s).
description: "constant rotary gallop, 4.34 m/s"
profile: constant:4.34
duration: 8.0
generator: python
plant:
  base: planar
