# drake-gait campaign campaigns/receding_3d_profiles.yaml --out out/acceptance/receding_3d_profiles --workers 2
# Issue 13's runs, part 2 (paper_ramp_receding_3d.yaml's configuration, unchanged), 30 s as the planar
# receding_robustness.yaml's: the gallop held (0 -> 4.34 m/s in 10 s, then held 20 s: issue 13 asks 10 s),
# 0 -> 4.5 m/s over 15 s and back to 0 over 15 s, and a seeded smooth random profile (accelerations up to 1 m/s^2,
# stops) of 20 s.
scenario: ../diagrams/paper_ramp_receding_3d.yaml
duration: 30.0
grid:
  profile: ["ramp:0:4.34:10", "csv:../campaigns/profiles/up_down_4p5.csv"]
random:
  samples: 1
  seed: 13
  profile: {kind: smooth, max_speed: 4.5, max_accel: 1.0, duration: 20}
