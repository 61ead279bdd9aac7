# How do the joint loads of a 250 N push change with the body? (Winter's proportions scaled to each body)
# gaitzmp sweep models/sweeps/body.yaml   (writes runs/body/; a 3 x 3 grid, sweep.png maps the peak torque)
name: body
base: push-250
mode: grid
axes:
  body.mass: [60.0, 80.0, 100.0]      # kg
  body.height: [1.6, 1.75, 1.9]       # m
figure: peak_torque_max_Nm_per_kg
