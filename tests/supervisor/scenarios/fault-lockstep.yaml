# The fault matrix's lockstep run (tests/supervisor/test_fault_matrix.cpp): SPIDER4 milling the
# paper-length part, so that the planner is still streaming when a fault lands, with both vendors
# in the run (plant and supervisor on Fast DDS, controller and planner on Cyclone DDS).
name: fault-lockstep
robot: spider4
program: ../../../planner/programs/spider4-milling-paper.gcode
feed_mm_min: 2400
timing: lockstep
seed: 7
duration_s: 8
controllers:
  - {name: ctl-main, law: pid_ff, strength: 20, dds: cyclonedds}
vendors: {planner: cyclonedds, supervisor: fastdds}
plant: {dds: fastdds}
