# The paper's experiment (Figures 11-19): a smooth speed ramp from standstill to 7.5 body lengths per
# second (4.5 m/s for the 0.6 m body) over 20 s, through all five gaits, planar (sagittal) base.
description: "paper ramp 0 -> 7.5 body lengths/s (walk to rotary gallop), planar base"
profile: paper-ramp
duration: null          # the ramp's own length, 20 s
generator: python
plant:
  base: planar
meshcat:
  record: true
