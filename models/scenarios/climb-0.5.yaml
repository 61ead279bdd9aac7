# Climbing a 0.5 rad slope (x along the slope): gravity rotated in the ground frame.
name: climb-0.5
body: {model: human13, mass: 80.0, height: 1.75}
ground: {slope: 0.5, friction: 1.0}
loads: []
stepping:
  pattern: [LDS, LSS, RDS, RSS, LDS, LSS, RDS, RSS, LDS]
  duration_bounds: {DS: [0.08, 0.4], SS: [0.3, 0.9]}     # s
  total_time: 2.6                                         # s
boundary:
  - {point: l_toe, at: start, x: 0.0}
  - {point: l_toe, at: end, x: 2.0}
samples_per_stage: 10
optimizer: {backend: ipopt, max_iterations: 500, tolerance: 1.0e-6}
