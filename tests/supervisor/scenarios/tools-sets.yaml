# A sets file for `hil reproduce --sets` (test_tools.cpp): two short lockstep runs, with made-up
# "paper" figures the test finds again in the printed table. Scenario paths are relative to here.
tools-pair:
  title: "Two short SPIDER4 runs (test of hil reproduce)"
  runs:
    - {scenario: tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.0123, mse_joint_deg: 0.0456, rmse_cartesian_cm: 0.0789, mse_cartesian_cm: 0.1011}}
    - {scenario: tools-spider4-rise.yaml, paper: {rmse_joint_deg: 0.0579, mse_joint_deg: 0.0848}}
