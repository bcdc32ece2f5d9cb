# The paper ramp with a free-floating (6 dof) trunk instead of the planar base: nothing keeps the
# robot in the sagittal plane but the symmetry of the gait.
description: "paper ramp 0 -> 7.5 body lengths/s, free-floating base"
profile: paper-ramp
duration: null
generator: python
plant:
  base: free
meshcat:
  record: true
