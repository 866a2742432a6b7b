# The controller on its own host (Fast DDS), plant, planner and supervisor on another (Cyclone DDS).
name: two-hosts-fastdds-controller
robot: spider4
program: ../../supervisor/programs/spider4-short.gcode
timing: lockstep
seed: 7
settle_s: 0.1
controllers:
  - {name: ctl-target, law: rise_ff_ag, strength: 20, dds: fastdds}
plant: {dds: cyclonedds, mass_scale: 1.05, inertia_scale: 1.05, encoder_noise_counts: 0.5}
disturbances:
  milling:
    enabled: true
    material: styrofoam
    teeth: 2
    tool_diameter_mm: 6
    stock_min_mm: [-50, -50, -20]
    stock_max_mm: [50, 50, 0]
vendors: {planner: cyclonedds, supervisor: cyclonedds}
