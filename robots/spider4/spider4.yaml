# SPIDER4 redundantly actuated 3T-2R machining PKM.
# Source: Escorcia-Hernandez, Chemori, Aguilar-Sierra, IEEE TCST 31(1) 2023 (seeds/002_*).
# SI units throughout (m, kg, kg*m^2, rad, s, N*m). Angles may be given in degrees where the key
# ends in _deg. Every value not in the paper is marked CHOICE and explained in README.md.

# --- Table I ------------------------------------------------------------------------------------
table_I:
  rear_arm_length: 0.535        # L: rear arm length
  forearm_length: 1.100         # l: forearm (parallelogram bar) length
  base_radius: 0.4              # R_b: radius of the circle of the motor pivots A_i
  plate_radius: 0.260           # R_p: radius of the circle of the plate joints C_i
  spindle_offset: 1.135         # S_offset: psi axis -> tool tip oS_S, along the tool axis
  wrist_offset: 0.198375        # A_offset: plate centre oN_N -> psi axis, along z_o
  plate_mass: 22.76             # m_na: traveling plate
  rear_arm_mass: 17.6           # m_ra: one rear arm
  forearm_mass: 4.64            # m_fa: one forearm (both parallelogram bars)
  rear_arm_inertia: 1.69        # I_arm: one rear arm about its motor axis
  actuator_inertia: 0.00223     # I_act: one base motor, motor side (datasheet, 22.3 kg*cm^2)
  spindle_motor_mass: 3.2       # m_s
  psi_motor_mass: 5.1           # m_psi
  phi_motor_mass: 11.2          # m_phi

# --- Values stated in the text ------------------------------------------------------------------
gravity: 9.81                   # g of eq. 3, acting along -y_o (the machine lies horizontally)
actuators:
  gear_ratio: 22                # 1:22 gearhead (sec. IV-A); the model uses I_act*ratio^2 at the
                                # joint. Put 1 here to use Table I's I_act literally (see README).
  parallel_torque_limit: 3100   # N*m, peak torque of each WITTENSTEIN TPMA110S (sec. IV-A)
  phi_torque_limit: 200         # N*m, STOBBER EZH501 peak torque (sec. IV-A)
  psi_torque_limit: 27          # N*m, HARMONIC DRIVE CHA-20A peak torque (sec. IV-A)
control:
  period_s: 0.0004              # 2.5 kHz (B&R APC910 sampling time, sec. IV-A)

# --- Geometry the paper omits (CHOICE) ----------------------------------------------------------
geometry:
  # alpha_i: direction of chain i in the base plane, from x_o towards y_o (y_o up). Chains 1, 2
  # below the delta axis and 3, 4 above, 90 deg apart: with gravity along -y_o this gives the
  # paper's torque signs (motors 1, 2 positive, 3, 4 negative, sec. IV-F) and a symmetric device.
  chain_angles_deg: [-135, -45, 45, 135]
  # L_c: motor axis -> rear-arm centre of mass. Table I's I_arm = 1.69 equals m_ra*L^2/3 = 1.679,
  # the inertia of a uniform bar about its end, whose centre of mass is at L/2.
  rear_arm_com_distance: 0.2675
  # Attachment points: A_i = R_b*[cos a_i, sin a_i, 0] (base plane z_o = 0), C_i = N + R_p*[cos a_i,
  # sin a_i, 0] (joints in the plate's own plane); no further offsets.

wrist:
  # Rotational inertia about each wrist axis (the masses ride with the plate as in eq. 4).
  # phi turns psi motor + spindle + fork (~8.3 kg at ~0.25 m radius plus the fork): ~0.8.
  phi_axis_inertia: 0.80        # CHOICE, kg*m^2
  # psi turns spindle motor and tool holder (3.2 kg, centre of mass ~0.25 m off the axis): ~0.25.
  psi_axis_inertia: 0.25        # CHOICE, kg*m^2

# --- Workspace (CHOICE) -------------------------------------------------------------------------
# Box of the operational coordinates [plate x, y, z, phi, psi]. The plate box holds the milling
# trajectories of sec. IV (a 1-inch styrofoam slab, part of a few hundred mm) with margin, keeps
# every chain far from its singular and unreachable configurations (worst condition number of the
# inverse Jacobian reported by test_spider4) and keeps the knee-out branch. Home is its centre.
workspace:
  x: [-0.20, 0.20]              # m
  y: [-0.20, 0.20]              # m
  z: [1.05, 1.40]               # m, plate distance from the base plane
  phi_deg: [-90, 90]
  psi_deg: [-30, 30]
