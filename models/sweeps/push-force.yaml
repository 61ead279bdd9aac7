# How do the joint torques, the lean and the friction needed grow with the push force?
# gaitzmp sweep models/sweeps/push-force.yaml   (writes runs/push-force/)
name: push-force
base: push-250                 # a built-in scenario's name, or a scenario file (relative to this file)
mode: grid                     # grid: every combination of the axes; zip: the axes side by side
axes:                          # a scenario field (dotted path, [i] for list items) -> its values
  loads[0].force[0]: {from: 0.0, to: -600.0, step: -100.0}   # inclusive range, N
