# drake-gait campaign experiments/locomotion/whole_body/trot_random_profiles.yaml --out out/trot_random
# The whole-body trot file at two frictions (2 runs of the file's own profile), and under 20 seeded
# smooth speed profiles (0-4.5 m/s, |accel| <= 1.5 m/s^2, stops included) at each: 40 runs of 20 s.
scenario: trot_whole_body.yaml
grid:
  plant.friction: [0.6, 1.0]
random:
  samples: 20
  seed: 1
  profile: {kind: smooth, max_speed: 4.5, max_accel: 1.5, duration: 20}
