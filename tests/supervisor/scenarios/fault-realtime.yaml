# The fault matrix's real-time run: fault-lockstep.yaml's, paced by the plant's clock.
name: fault-realtime
robot: spider4
program: ../../../planner/programs/spider4-milling-paper.gcode
feed_mm_min: 2400
timing: realtime
seed: 7
duration_s: 6
controllers:
  - {name: ctl-main, law: pid_ff, strength: 20, dds: cyclonedds}
vendors: {planner: cyclonedds, supervisor: fastdds}
plant: {dds: fastdds}
