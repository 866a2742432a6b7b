# A sets file for `hil reproduce --sets` (test_tools.cpp): two short lockstep runs, with made-up
# "paper" figures the test finds again in the printed table. Scenario paths are relative to here.
tools-pair:
  title: "Two short SPIDER4 runs (test of hil reproduce)"
  runs:
    - {scenario: tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.0123, mse_joint_deg: 0.0456, rmse_cartesian_cm: 0.0789, mse_cartesian_cm: 0.1011}}
    - scenario: tools-spider4-rise.yaml
      paper: {rmse_joint_deg: 0.0579, mse_joint_deg: 0.0848, task_time_s: 3.5, ks_floor: 33,
              torque_motors_1_2_nm: [100, 270], torque_motors_3_4_nm: [-350, -100]}
# The same runs with a scenario key changed for every run (as the shipped *-uncalibrated sets do).
tools-pair-edited:
  title: "Two short SPIDER4 runs, 0.4 s each (test of a set's `set:`)"
  set: {duration_s: 0.4, plant.geometry_offset_m: 0.0001}
  runs:
    - {scenario: tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.0123}}
    - {scenario: tools-spider4-rise.yaml, paper: {rmse_joint_deg: 0.0579}}
# A study on the gearheads (test of a study's figure and findings): the catalogue's soft
# gearhead, where the paper's gains saturate the motors, and a stiff one, where they do not.
tools-gearhead-study:
  title: "A short SPIDER4 run against the gearheads' rigidity (test of a study)"
  set: {duration_s: 0.6, plant.gearhead_backlash_arcmin: 1, plant.geometry_offset_m: 1.5e-6}
  sweep: {plant.gearhead_stiffness_nm_per_arcmin: [220, 100000]}
  runs:
    - {scenario: tools-spider4-rise.yaml}
