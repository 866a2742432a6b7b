# A run long enough (simulated 20 s) for `hil swap` and `hil inject` from another terminal.
name: spider4-tools
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
seed: 7
duration_s: 20
controllers:
  - {name: ctl-pid, law: pid_ff, strength: 20, dds: fastdds}
  - {name: ctl-rise, law: rise_ff_ag, strength: 10, dds: cyclonedds}
plant: {dds: fastdds}
