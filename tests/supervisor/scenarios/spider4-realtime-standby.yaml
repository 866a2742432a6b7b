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
# PID FF and PID: the subject is ownership, and these laws ride through the late answers a shared
# 2-core VM gives (the real-time benchmark: no safe stop up to 64 % late). RISE FF AG, which this
# scenario first used, left the workspace in a fresh-clone CI run with 10.6 % of its answers late.
controllers:
  - {name: ctl-ff, law: pid_ff, strength: 20, dds: fastdds}
  - {name: ctl-pid, law: pid, strength: 10, dds: fastdds}
swaps:
  - {at_s: 0.8, to: ctl-pid}
vendors: {planner: fastdds, supervisor: fastdds}
plant: {dds: fastdds, watchdog_periods: 250}
# Measured, not judged: on a shared 2-core machine many answers are late; this is about ownership.
verdict: {max_late_share: 1.0}
