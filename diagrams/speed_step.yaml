# A step in the commanded speed, walk (1.19 m/s) to trot (2.69 m/s) at t = 4 s, with the core's
# critically damped speed smoother on so that the generator sees a smooth speed change.
description: "speed step 1.19 -> 2.69 m/s at 4 s, speed smoother tau = 0.3 s"
profile: step:1.19:2.69:4.0
duration: 10.0
generator: python
params:
  speed_filter_time_constant: 0.3
plant:
  base: planar
