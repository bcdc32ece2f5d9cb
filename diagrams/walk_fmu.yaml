# walk.yaml with the C generator (the FMI 2 FMU through FmuGaitGenerator) in place of the Python one:
# the same ports, the same samples, so the same run.
description: "constant walk, 1.19 m/s, FMU generator"
profile: constant:1.19
duration: 8.0
generator: fmu
fmu: ""                 # "" = the FMU of the current C sources (built into the user cache on first use)
plant:
  base: planar
