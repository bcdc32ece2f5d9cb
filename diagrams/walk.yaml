# Constant walk at the walk's characteristic speed v_1 = 1.98 body lengths/s (1.19 m/s).
description: "constant walk, 1.19 m/s"
profile: constant:1.19
duration: 8.0
generator: python
plant:
  base: planar
