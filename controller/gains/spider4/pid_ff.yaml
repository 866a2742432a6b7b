# SPIDER4, PID FF (PID + the nominal feedforward of eq. 15), from Table II (Escorcia-Hernández et al.).
# Tuned: Table II's gains read as joint-side values leave the simulated machine on its stops
# (K_P = 160 N·m/rad against ~300 N·m of gravity on q1..q4: PID alone hit the workspace limit and
# the plant's safe stop). Table II is taken as motor-side gains, the SPIDER4 motors driving
# through the 1:22 gearhead of sec. IV-A: reflected to the joint (encoder and torque at the
# gearhead output, as robots/spider4 models them) a torque-per-angle gain scales by 22² = 484:
#   K_P = 160·484 = 77440, K_I = 80·484 = 38720, K_D = 20·484 = 9680.
robot: spider4
law: pid_ff
# T_s = 0.4 ms (2.5 kHz, sec. IV-A).
sample_period_s: 0.0004
# Joint velocities by numerical differentiation of the encoder positions at 0.4 ms (sec. IV-A):
# backward difference through a first-order low-pass at this cutoff (VelocityEstimator). The
# paper differentiates plainly; measured on case study 2 at 1200 mm/min (the paper-length part,
# calibrated machine), the plain difference (0 here) gives RISE FF AG 11.9 µm Cartesian RMSE from
# the encoders against 11.7 µm, RISE 18.5 against 17.9, and torques on motors 1-2 of −11..447 N·m
# against 81..345 (Fig. 14: 100..270): half-count encoder noise differentiated at 0.4 ms. So the
# filter stays.
velocity_filter_cutoff_hz: 250.0
positioning:                 # q1..q4, the delta-like positioning device (N·m, rad)
  actuators: [0, 1, 2, 3]
  kp: 77440.0                # Table II 160 × 484
  ki: 38720.0                # Table II 80 × 484
  kd: 9680.0                 # Table II 20 × 484
wrist:                       # φ, ψ motors: outside the paper's study, a PD (+ the law's feedforward)
  actuators: [4, 5]
  # Critically damped at ω = 60 rad/s on the axis inertias of robots/spider4 (I_φ 0.80, I_ψ 0.25 kg·m²):
  # kp = I ω², kd = 2 I ω.
  kp: [2880.0, 900.0]
  kd: [96.0, 30.0]
  # The PD has no integral to back-calculate; a hand-over offset fades with this time constant.
  transfer_time_constant_s: 0.05
