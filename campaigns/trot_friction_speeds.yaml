# drake-gait campaign campaigns/trot_friction_speeds.yaml --out out/trot_campaign
# The paper-faithful trot file at the walk's and the trot's speeds on three frictions: 6
# runs of 4 s.
scenario: ../diagrams/trot.yaml
duration: 4.0
grid:
  profile: ["constant:1.19", "constant:2.69"]
  plant.friction: [0.6, 0.8, 1.0]
