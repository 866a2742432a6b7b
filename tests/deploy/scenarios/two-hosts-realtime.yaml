# Real time across hosts: the plant steps on the wall clock (SPIDER4, 0.4 ms) and a late answer is
# a held command, counted. The watchdog brakes after 2000 silent periods (0.8 s), not 5: on a
# shared machine the run is measured rather than stopped at the first stall.
name: two-hosts-realtime
robot: spider4
program: ../../supervisor/programs/spider4-short.gcode
timing: realtime
seed: 7
settle_s: 0.1
controllers:
  - {name: ctl-target, law: pid_ff, strength: 20, dds: cyclonedds}
plant: {dds: fastdds, watchdog_periods: 2000}
# Measured, not judged: the test accounts for every step instead (two_hosts_run.sh).
verdict: {max_late_share: 1.0}
vendors: {planner: fastdds, supervisor: fastdds}
