# Two steps of pushing (5 stages): the sweep tests' cheap base scenario.
name: short-push
body: {model: human13, mass: 75.0, height: 1.75}
loads:
  - {point: shoulder, force: [-100.0, 0.0]}
stepping:
  pattern: [LDS, LSS, RDS, RSS, LDS]
  duration_bounds: {DS: [0.08, 0.4], SS: [0.3, 0.9]}
  total_time: 1.3
boundary:
  - {point: l_toe, at: start, x: 0.0}
  - {point: l_toe, at: end, x: 1.0}
