name: arrow-short
robot: arrow
program: ../programs/arrow-short.gcode
timing: lockstep
seed: 7
settle_s: 0.1
controllers:
  - {name: ctl-main, law: pidff, strength: 20, dds: cyclonedds}
plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05}
# Every step in signals.csv, round-trip exact: the tests recompute the papers' criteria from it.
record: {every_step: true}
