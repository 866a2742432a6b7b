# The live view's browser test (tests/supervisor/test_live_view.py): two controllers and no
# scheduled swap, so the page's swap button is the only hand-over; lockstep, so the run is long
# enough in wall time for the page to be looked at while it goes.
name: live-view
robot: spider4
program: ../programs/spider4-short.gcode
timing: lockstep
seed: 7
duration_s: 20
controllers:
  - {name: ctl-pid, law: pid_ff, strength: 20, dds: fastdds}
  - {name: ctl-rise, law: rise_ff_ag, strength: 10, dds: cyclonedds}
plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05}
