# The secured run of tests/supervisor/test_security.py: one controller, lockstep, long enough in
# wall time for intruders started after the first step to be discovered, handshake and fail.
# The test sets the vendors (plant.dds, controllers.0.dds, vendors.*) and `security`.
name: security
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
seed: 7
duration_s: 12
controllers:
  - {name: ctl-main, law: pid_ff, strength: 20, dds: fastdds}
plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05, encoder_noise_counts: 0.5}
vendors: {planner: fastdds, supervisor: fastdds}
