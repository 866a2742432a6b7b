# SPIDER4, RISE FF AG (eq. 14-19), from Table II (Escorcia-Hernández et al.).
# Tuned: Table II's gains read as joint-side values (K_s + 1 = 34 N·m·s/rad) are far too soft for
# ~300 N·m of gravity on q1..q4 (PID with Table II gains hit the workspace limit). Table II is
# taken as motor-side gains behind the 1:22 gearhead (sec. IV-A) and reflected to the joint:
# torque-per-e2 gains scale by 22² = 484 ((K_s + 1)·484 − 1), torques by 22 (β), rates (Λ1, Λ2)
# are unchanged.
# The adaptive part K̄s |η| is reflected like K_s (× 484); Λ̄2 |η| is a rate and kept.
robot: spider4
law: rise_ff_ag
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
positioning:
  actuators: [0, 1, 2, 3]
  lambda1: 110.0             # Table II
  lambda2_bar: 3500.0        # Table II  Λ̄2
  ks_bar: 1694000.0          # Table II  K̄s 3500 × 484
  beta: 11.0                 # Table II 0.5 × 22
  k2: 16455.0                # Table II 33: (33 + 1)·484 − 1, minimum of K_s(t)
  k3: 1.0                    # Table II  minimum of Λ2(t)
wrist:                       # φ, ψ motors: outside the paper's study, a PD (+ the law's feedforward)
  actuators: [4, 5]
  # Critically damped at ω = 60 rad/s on the axis inertias of robots/spider4 (I_φ 0.80, I_ψ 0.25 kg·m²):
  # kp = I ω², kd = 2 I ω.
  kp: [2880.0, 900.0]
  kd: [96.0, 30.0]
  # The PD has no integral to back-calculate; a hand-over offset fades with this time constant.
  transfer_time_constant_s: 0.05
