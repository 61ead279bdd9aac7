# How do posture, speed and joint loads change with the slope, downhill to steep uphill? (Leroux et al. 2002;
# McIntosh et al. 2006)
# gaitzmp sweep models/sweeps/slope.yaml   (writes runs/slope/)
name: slope
base: climb-0.5          # a built-in scenario: the walk's steps and ends, climbed along the slope
mode: grid
axes:
  ground.slope: {from: -0.2, to: 0.5, step: 0.1}   # rad, + uphill
