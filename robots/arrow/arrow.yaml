# ARROW parameters (Saied et al. 2019). SI units unless a name says otherwise.
# Table 1 values are the paper's; every other value is a choice explained beside it and in
# robots/arrow/README.md. Frames: base frame with e_x along the slider tracks, e_z up; the
# platform frame turns by θz about e_z at the TCP P (sec. 2.3.1: P ≡ TCP).

table1:
  simple_cart_mass_kg: 11.1
  parallelogram_cart_mass_kg: 11.34
  simple_arm_linear_mass_kg_per_m: 1.744
  parallelogram_arm_linear_mass_kg_per_m: 3.488
  simple_arm_length_m: 0.96            # L_s (arms I, II, V, VI)
  parallelogram_arm_length_m: 0.61     # L_p (arms III, IV)
  platform_mass_kg: 10.2
  platform_inertia_kgm2: 0.414         # I_platform of eq. 19, about e_z through the TCP
  turntable_actuator_inertia_kgm2: 0.004   # I_act of eq. 23
  turntable_total_inertia_kgm2: 1.204      # I_T of eq. 23 (Table 1 "total"), so I_txx = 1.196

geometry:
  # Three horizontal tracks, stacked on one vertical plane y = track_y_m, at z = +L_z (A_1, A_2),
  # 0 (A_3, A_4) and -L_z (A_5, A_6): Fig. 7 shows L_z between A_i and A_{i+2}.
  track_spacing_z_m: 0.45              # L_z. With a below, L_z - a = 0.20 m > the 0.15 m z range, so
                                       # the simple arms never turn horizontal inside the workspace
                                       # (L_1ᵀe_z = 0 and L_5ᵀe_z = 0 of eq. 34 stay out of it) and
                                       # eq. 1 (L_z > a) holds.
  platform_joint_z_m: 0.25             # a: D_1 ≡ D_2 at z = +a, D_5 ≡ D_6 at z = -a in the platform
                                       # frame (on its yz plane, so at distance a from its y axis).
  track_y_m: 0.0                       # y_i of all A_i (the tracks' plane is the base frame's y = 0).
  outer_joint_y_m: -0.05               # y of D_1 ≡ D_2 and D_5 ≡ D_6 in the platform frame: 5 cm behind
                                       # the tool tip. D_i ≡ D_{i+1} makes x_di = x_d(i+1) of eq. 2.
  middle_joint_y_m: -0.25              # y of D_3 ≡ D_4 (centre of the parallelograms' revolute pair,
                                       # on the platform's y axis, Fig. 8). The 0.20 m lever to the
                                       # outer joints is what the parallelograms turn θz with.
  r_m: 0.06                            # r_i = |B_iC_i| (eq. 5), all chains: the link B_iC_iD_i's length
                                       # along the arm plane.
  r_prime_m: 0.04                      # r'_i = |C_iD_i| (eq. 4), all chains: the link's side offset.
  platform_body_com_m: [0.01, -0.08]   # platform + spindle CoM in the platform frame (x, y): the spindle
                                       # motor sits behind the tool tip, slightly off centre in x. The
                                       # cluster's b of eq. 17 follows from it and the arm halves at B_i.
  workspace_center_y_m: 0.55           # y0 of eq. 25; the turntable axis passes through (0, y0, 0). With
                                       # the tracks at y = 0 the arms then reach 0.5 m (outer joints)
                                       # and 0.3 m (middle joint) in y at the centre: u_i = |q_i - x_di|
                                       # stays >= 0.39 m over the workspace, well away from eq. 30.
  spindle_offset_m: [0.0, 0.0, 0.0]    # tool tip - P in the platform frame. Zero: the paper's P is the
                                       # TCP (sec. 2.3.1) and eq. 25 centres it on the turntable axis;
                                       # set it for a tool whose tip is not at P.
  gravity_mps2: 9.8                    # g of eq. 17

limits:
  actuator_stroke_m: 1.5               # eq. 25: -1.5 m <= q_i <= 1.5 m. The model exposes the largest x
                                       # interval that keeps every q_i inside for all y, z, θz of the box.
  y_half_range_m: 0.15                 # eq. 25: |y - y0| <= 0.15 m
  z_half_range_m: 0.15                 # eq. 25: |z| <= 0.15 m
  theta_z_limit_deg: 45.0              # eq. 25 and sec. 2.1
  theta_x_limit_deg: 45.0              # eq. 25
  linear_force_limit_n: 2500.0         # ETEL ILM12-060 peak force (sec. 5.1)
  turntable_torque_limit_nm: 127.0     # ETEL TMB0140-100-3RBS peak torque (sec. 5.1)
  period_s: 0.0002                     # 5 kHz control loop (sec. 5.1)
