# How do posture and joint loads change with the height of a cart's handle? (Hoozemans et al. 1998)
# gaitzmp sweep models/sweeps/handle-height.yaml   (writes runs/handle-height/)
name: handle-height
base: ../examples/push-250-handle.yaml   # a scenario file, relative to this file
mode: grid
axes:
  loads[0].handle: {from: 0.8, to: 1.3, step: 0.1}   # m above the ground
