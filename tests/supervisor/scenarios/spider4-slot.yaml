# Milling evidence: a straight slot along +x in aluminium 7075 (2 teeth, 6 mm tool, 0.5 mm deep,
# 300 mm/min, 12000 rpm). The test checks the applied wrench against Altintas's slotting closed
# form and the tracking error against the same run without milling (spider4-slot-no-milling.yaml).
name: spider4-slot
robot: spider4
program: ../programs/spider4-slot.gcode
timing: lockstep
seed: 3
settle_s: 0.1
controllers:
  - {name: ctl-main, law: rise_ff_ag, strength: 20, dds: fastdds}
plant: {dds: fastdds}
disturbances:
  milling:
    enabled: true
    material: aluminium_7075
    teeth: 2
    tool_diameter_mm: 6
    stock_min_mm: [-50, -50, -20]
    stock_max_mm: [50, 50, 0]
record: {every_step: true}
