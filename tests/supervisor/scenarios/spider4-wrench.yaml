name: spider4-wrench
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
seed: 7
settle_s: 0.1
controllers:
  - {name: ctl-main, law: rise_ff_ag, strength: 20, dds: fastdds}
plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05, encoder_noise_counts: 0.5}
disturbances:
  milling:
    enabled: true
    material: styrofoam
    teeth: 2
    tool_diameter_mm: 6
    stock_min_mm: [-50, -50, -20]
    stock_max_mm: [50, 50, 0]
  wrenches:
    # along the spindle axis, so the wrist motors (ψ: 27 N·m at a 1.1 m spindle) are not the limit
    - {kind: step, at_s: 0.4, duration_s: 0.3, force_n: [0, 0, 800]}
    - {kind: sine, at_s: 0.8, duration_s: 0.2, force_n: [0, 0, 400], frequency_hz: 40}
