# SPIDER4 case study 2 (Tables IV-V): milling styrofoam at 24000 mm/min, rise_ff.
name: spider4-cs2-rise_ff-24000
robot: spider4
program: planner/programs/spider4-milling-paper.gcode   # the paper's task length (planner/programs/generate_programs.py)
feed_mm_min: 24000
timing: lockstep
seed: 1
controllers:
  - {name: ctl-rise-ff, law: rise_ff, strength: 20}
plant:
  dds: fastdds
  mass_scale: 1.05
  inertia_scale: 1.05
  geometry_offset_m: 1.5e-6     # calibrated: the residual the paper's K_s and Λ2 traces allow (README)
  encoder_noise_counts: 0.5
disturbances:
  milling:
    enabled: true
    material: styrofoam
    teeth: 2
    tool_diameter_mm: 6
    max_axial_depth_mm: 20
    stock_min_mm: [-110, -70, -25.4]
    stock_max_mm: [110, 70, 0]
