# The README's main job: SPIDER4 under RISE FF AG milling the case-study-2 part at 2400 mm/min,
# with milling forces, in lockstep (deterministic numbers on any machine and vendor pairing).
name: default
robot: spider4
program: planner/programs/spider4-milling.gcode
feed_mm_min: 2400
timing: lockstep
seed: 1
controllers:
  - {name: ctl-rise-ff-ag, law: rise_ff_ag, strength: 20, dds: fastdds}
vendors: {planner: fastdds, supervisor: fastdds}
plant:
  dds: fastdds
  mass_scale: 1.05        # the true machine is 5 % heavier than the controller's model
  inertia_scale: 1.05
  geometry_offset_m: 1.5e-6  # a calibrated machine, as the paper's (README "The papers' machines")
  encoder_noise_counts: 0.5
disturbances:
  milling:
    enabled: true
    material: styrofoam   # what SPIDER4's case study 2 machined
    teeth: 2
    tool_diameter_mm: 6
    max_axial_depth_mm: 20
    # the 1 in plate the program mills, in program coordinates
    stock_min_mm: [-110, -70, -25.4]
    stock_max_mm: [110, 70, 0]
# security: true          # DDS Security for every process (deploy/security/README.md)
# security_folder: DIR    # default: HIL_SECURITY_DIR or ~/.local/share/hil/security
