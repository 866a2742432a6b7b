name: spider4-swap
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
lockstep_placement: paired   # the plant and ctl-pid on one CPU (HilRun tests check it)
seed: 7
settle_s: 0.1
controllers:
  - {name: ctl-pid, law: pid_ff, strength: 20, dds: fastdds}
  - {name: ctl-rise, law: rise_ff_ag, strength: 10, dds: cyclonedds}
swaps:
  - {at_s: 0.6, to: ctl-rise}
plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05}
