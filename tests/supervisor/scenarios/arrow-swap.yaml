# ARROW hands over from PID to PIDFF mid-move, with a scripted push before it: the record of
# both laws' internals must be the same on every lockstep run.
name: arrow-swap
robot: arrow
program: ../programs/arrow-short.gcode
timing: lockstep
seed: 7
settle_s: 0.1
controllers:
  - {name: ctl-pid, law: pid, strength: 20, dds: cyclonedds}
  - {name: ctl-pidff, law: pidff, strength: 10, dds: fastdds}
swaps:
  - {at_s: 0.1, to: ctl-pidff}
disturbances:
  wrenches:
    - {kind: step, at_s: 0.05, duration_s: 0.05, force_n: [0, 0, 40]}
plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05, geometry_offset_m: 0.0001, encoder_noise_counts: 0.5}
