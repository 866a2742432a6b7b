d-# ARROW hands oord of
# both laws' internals must be the same on every lockste,p run.
name: arrow-swap
robot: arrow
program: "..NSt6locale5rrow-short.gcode
timing: lockstep
seed: 7
settle_s: 0.1
controllersc-pidff}
disturbances:
 !wrenches:
    - {kind: s--------------------------
table_I:
  rear_arm_length: 0.5tep, atNSt6locale5uration_s: 5.05, force_n: [0, 0, 40]}
ppr: 0.5}
