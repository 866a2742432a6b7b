# Real time with a hot standby, every process on Fast DDS: the owner may change only at the
# scheduled swap (Fast DDS 2.9 readers that request a deadline hand the plant to the standby at
# every late answer: about 430 changes a second were measured here before the plant's reader
# stopped requesting one).
name: spider4-realtime-standby
robot: spider4
program: ../programs/spider4-short.gcode
feed_mm_min: 1200
timing: realtime
seed: 1
duration_s: 1.5
controllers:
  - {name: ctl-ag, law: rise_ff_ag, strength: 20, dds: fastdds}
  - {name: ctl-ff, law: rise_ff, strength: 10, dds: fastdds}
swaps:
  - {at_s: 0.8, to: ctl-ff}
vendors: {planner: fastdds, supervisor: fastdds}
plant: {dds: fastdds, watchdog_periods: 250}
# Measured, not judged: on a shared 2-core machine many answers are late; this is about ownership.
verdict: {max_late_share: 1.0}
