# Scenario sets that rerun the structure of the papers' experiments, with the papers' figures.
# Units: ARROW Table 3 in m and deg; SPIDER4 Tables III-V: joint in deg, Cartesian in cm.
# The scenarios model the papers' calibrated machines (residual attachment offsets of 3 µm on
# ARROW, 1.5 µm on SPIDER4, σ per coordinate; README "The papers' machines" says how the papers
# bound them). The *-uncalibrated sets rerun the same runs with 0.2 mm offsets (`set:` changes a
# scenario key of every run, as `hil run --set` does).
arrow-table3:
  title: "ARROW, PIDFF on the pyramid (Saied et al., Table 3)"
  runs: &arrow-table3
    - scenario: arrow-pyramid-pidff.yaml
      paper: {rmse_cartesian_m: 7.0574e-06, rmse_rotational_deg: 0.0170, rmse_joint_m: 6.8796e-06}
spider4-case1:
  title: "SPIDER4 case study 1, free motion (Escorcia-Hernandez et al., Table III, joint space)"
  runs: &spider4-case1
    - {scenario: spider4-cs1-pid.yaml, paper: {rmse_joint_deg: 0.0579, mse_joint_deg: 0.0848}}
    - {scenario: spider4-cs1-pid_ff.yaml, paper: {rmse_joint_deg: 0.0570, mse_joint_deg: 0.0792}}
    - {scenario: spider4-cs1-rise_ff_ag.yaml, paper: {rmse_joint_deg: 0.04721, mse_joint_deg: 0.0739}}
spider4-case2:
  title: "SPIDER4 case study 2, milling (Escorcia-Hernandez et al., Tables IV-V, Figs. 10-24)"
  # Besides the tables, what the text reads off the figures: the task time (154 s, 69 s; Figs.
  # 10, 15), RISE FF AG's K_s and Λ2 floors and peaks in Table II's scale (Figs. 12-13, 17-18,
  # 22-23) and its torques per motor pair (Figs. 14, 19, 24). At 24000 mm/min the text gives
  # no task time, and Λ2 only "exceeds 10" (Fig. 23): a bound, not compared.
  runs: &spider4-case2
    - {scenario: spider4-cs2-rise-1200.yaml, paper: {rmse_joint_deg: 0.0592, mse_joint_deg: 0.0826, rmse_cartesian_cm: 0.0383, mse_cartesian_cm: 0.0534, task_time_s: 154}}
    - {scenario: spider4-cs2-rise_ff-1200.yaml, paper: {rmse_joint_deg: 0.0546, mse_joint_deg: 0.0773, rmse_cartesian_cm: 0.0367, mse_cartesian_cm: 0.0519, task_time_s: 154}}
    - scenario: spider4-cs2-rise_ff_ag-1200.yaml
      paper: {rmse_joint_deg: 0.0449, mse_joint_deg: 0.0606, rmse_cartesian_cm: 0.0309, mse_cartesian_cm: 0.0417, task_time_s: 154,
              ks_floor: 33, ks_peak: 36, lambda2_floor: 1, lambda2_peak: 4,
              torque_motors_1_2_nm: [100, 270], torque_motors_3_4_nm: [-350, -100]}
    - {scenario: spider4-cs2-rise-2400.yaml, paper: {rmse_joint_deg: 0.0618, mse_joint_deg: 0.0889, rmse_cartesian_cm: 0.0405, mse_cartesian_cm: 0.0582, task_time_s: 69}}
    - {scenario: spider4-cs2-rise_ff-2400.yaml, paper: {rmse_joint_deg: 0.0566, mse_joint_deg: 0.0827, rmse_cartesian_cm: 0.0380, mse_cartesian_cm: 0.0555, task_time_s: 69}}
    - scenario: spider4-cs2-rise_ff_ag-2400.yaml
      paper: {rmse_joint_deg: 0.0461, mse_joint_deg: 0.0645, rmse_cartesian_cm: 0.0319, mse_cartesian_cm: 0.0446, task_time_s: 69,
              ks_floor: 33, ks_peak: 37, lambda2_floor: 1, lambda2_peak: 5,
              torque_motors_1_2_nm: [100, 400], torque_motors_3_4_nm: [-400, -100]}
    - {scenario: spider4-cs2-rise-24000.yaml, paper: {rmse_joint_deg: 0.1796, mse_joint_deg: 0.2598, rmse_cartesian_cm: 0.1425, mse_cartesian_cm: 0.2061}}
    - {scenario: spider4-cs2-rise_ff-24000.yaml, paper: {rmse_joint_deg: 0.1051, mse_joint_deg: 0.1714, rmse_cartesian_cm: 0.0794, mse_cartesian_cm: 0.1294}}
    - scenario: spider4-cs2-rise_ff_ag-24000.yaml
      paper: {rmse_joint_deg: 0.1007, mse_joint_deg: 0.1612, rmse_cartesian_cm: 0.0782, mse_cartesian_cm: 0.1242,
              ks_floor: 33, ks_peak: 44, lambda2_floor: 1,
              torque_motors_1_2_nm: [-200, 600], torque_motors_3_4_nm: [-600, 20]}
arrow-table3-uncalibrated:
  title: "ARROW, PIDFF on the pyramid, uncalibrated machine: 0.2 mm attachment offsets (Table 3's figures)"
  set: {plant.geometry_offset_m: 0.0002}
  runs: *arrow-table3
spider4-case1-uncalibrated:
  title: "SPIDER4 case study 1, uncalibrated machine: 0.2 mm attachment offsets (Table III's figures)"
  set: {plant.geometry_offset_m: 0.0002}
  runs: *spider4-case1
spider4-case2-uncalibrated:
  title: "SPIDER4 case study 2, uncalibrated machine: 0.2 mm attachment offsets (Tables IV-V's figures)"
  set: {plant.geometry_offset_m: 0.0002}
  runs: *spider4-case2
# A study beyond the papers: case study 2's three laws at 1200 and 2400 mm/min against the
# calibration error (σ of the attachment offsets, from the calibrated 1.5 µm to the 0.2 mm of the
# uncalibrated machine). A `sweep:` runs every scenario once per value, in one process; the set's
# folder gets calibration.png (RMSE and the adaptive gains' peaks against the offset).
spider4-calibration:
  title: "SPIDER4 case study 2 against the calibration error: at what offset does the adaptive law stop paying?"
  sweep: {plant.geometry_offset_m: [0, 1.0e-6, 1.5e-6, 3.0e-6, 1.0e-5, 2.0e-5, 3.0e-5, 5.0e-5, 1.0e-4, 2.0e-4]}
  runs:
    - {scenario: spider4-cs2-rise-1200.yaml}
    - {scenario: spider4-cs2-rise_ff-1200.yaml}
    - {scenario: spider4-cs2-rise_ff_ag-1200.yaml}
    - {scenario: spider4-cs2-rise-2400.yaml}
    - {scenario: spider4-cs2-rise_ff-2400.yaml}
    - {scenario: spider4-cs2-rise_ff_ag-2400.yaml}
# Two studies beyond the papers (README "The papers' machines"): case study 2 on the calibrated
# machine with compliant gearheads on the four positioning motors (plant/README.md "Gearheads":
# the WITTENSTEIN TP+ family at ratio 22 has ≤ 1 arcmin of backlash and a torsional rigidity of
# 220 N·m/arcmin, TP050 MA, to about 1000 for the larger sizes). The first sweeps that rigidity from the
# catalogue's to a hundred times it; the second, at the catalogue's, the gearheads' damping ratio,
# which no catalogue gives. Each draws against-KEY.png and says where the commands saturate.
spider4-gearheads:
  title: "SPIDER4 case study 2 on compliant gearheads with 1 arcmin of backlash, against their torsional rigidity"
  set: {plant.gearhead_backlash_arcmin: 1}
  sweep: {plant.gearhead_stiffness_nm_per_arcmin: [220, 500, 1000, 3000, 10000, 30000, 100000]}
  runs:
    - {scenario: spider4-cs2-rise-2400.yaml}
    - {scenario: spider4-cs2-rise_ff-2400.yaml}
    - {scenario: spider4-cs2-rise_ff_ag-2400.yaml}
    - {scenario: spider4-cs2-rise-24000.yaml}
    - {scenario: spider4-cs2-rise_ff-24000.yaml}
    - {scenario: spider4-cs2-rise_ff_ag-24000.yaml}
spider4-gearhead-damping:
  title: "SPIDER4 case study 2 on the catalogue's gearheads (220 N·m/arcmin, 1 arcmin), against their damping ratio"
  set: {plant.gearhead_stiffness_nm_per_arcmin: 220, plant.gearhead_backlash_arcmin: 1}
  sweep: {plant.gearhead_damping_ratio: [0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 4]}
  runs:
    - {scenario: spider4-cs2-rise-2400.yaml}
    - {scenario: spider4-cs2-rise_ff-2400.yaml}
    - {scenario: spider4-cs2-rise_ff_ag-2400.yaml}
