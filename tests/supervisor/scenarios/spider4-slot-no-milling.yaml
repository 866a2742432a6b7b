# The milling evidence run without milling (spider4-slot.yaml), for the difference it makes.
name: spider4-slot-no-milling
robot: spider4
program: ../programs/spider4-slot.gcode
timing: lockstep
seed: 3
settle_s: 0.1
controllers:
  - {name: ctl-main, law: rise_ff_ag, strength: 20, dds: fastdds}
plant: {dds: fastdds}
record: {every_step: true}
