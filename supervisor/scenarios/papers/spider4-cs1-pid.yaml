# SPIDER4 case study 1 (Table III): free motion, pid.
name: spider4-cs1-pid
robot: spider4
program: planner/programs/spider4-free-motion.gcode
timing: lockstep
seed: 1
controllers:
  - {name: ctl-pid, law: pid, strength: 20}
plant:
  dds: fastdds
  mass_scale: 1.05
  inertia_scale: 1.05
  geometry_offset_m: 1.5e-6     # calibrated: the residual the paper's K_s and Λ2 traces allow (README)
  encoder_noise_counts: 0.5
