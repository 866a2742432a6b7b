# Test scenario of `hil reproduce --sets` and report.py (test_tools.cpp): the short SPIDER4 cut
# of spider4-short.yaml under RISE, every process on Cyclone DDS, lockstep (a few seconds of wall).
name: tools-spider4-rise
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
seed: 11
settle_s: 0.1
controllers:
  - {name: ctl-main, law: rise, strength: 20, dds: cyclonedds}
vendors: {planner: cyclonedds, supervisor: cyclonedds}
plant: {dds: cyclonedds, mass_scale: 1.05, inertia_scale: 1.05, geometry_offset_m: 0.0002, encoder_noise_counts: 0.5}
disturbances:
  milling:
    enabled: true
    material: styrofoam
    teeth: 2
    tool_diameter_mm: 6
    stock_min_mm: [-50, -50, -20]
    stock_max_mm: [50, 50, 0]
