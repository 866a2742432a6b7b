# Long enough (simulated 30 s) that a killed controller is noticed mid-run.
name: spider4-long
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
seed: 7
duration_s: 30
controllers:
  - {name: ctl-main, law: rise_ff_ag, strength: 20, dds: fastdds}
plant: {dds: fastdds}
