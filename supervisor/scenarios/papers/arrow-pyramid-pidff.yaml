# ARROW (Table 3): PIDFF milling the squared pyramid from a cube.
name: arrow-pyramid-pidff
robot: arrow
program: planner/programs/arrow-pyramid.gcode
timing: lockstep
seed: 1
controllers:
  - {name: ctl-pidff, law: pidff, strength: 20}
plant:
  dds: fastdds
  mass_scale: 1.05
  inertia_scale: 1.05
  geometry_offset_m: 3.0e-6     # calibrated: the residual Table 3's joint RMSE allows (README)
  encoder_noise_counts: 0.5
