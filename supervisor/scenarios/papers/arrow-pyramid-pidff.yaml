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
  geometry_offset_m: 0.0002
  encoder_noise_counts: 0.5
