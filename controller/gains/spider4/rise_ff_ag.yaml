# SPIDER4, RISE FF AG (eq. 14-19), Table II gains (Escorcia-Hernández et al.).
robot: spider4
law: rise_ff_ag
# T_s = 0.4 ms (2.5 kHz, sec. IV-A).
sample_period_s: 0.0004
# Joint velocities by numerical differentiation of the encoder positions at 0.4 ms (sec. IV-A):
# backward difference through a first-order low-pass at this cutoff (VelocityEstimator).
velocity_filter_cutoff_hz: 250.0
positioning:
  actuators: [0, 1, 2, 3]
  lambda1: 110.0             # Table II
  lambda2_bar: 3500.0        # Table II  Λ̄2
  ks_bar: 3500.0             # Table II  K̄s
  beta: 0.5                  # Table II
  k2: 33.0                   # Table II  minimum of K_s(t)
  k3: 1.0                    # Table II  minimum of Λ2(t)
wrist:                       # φ, ψ motors: outside the paper's study, a PD (+ the law's feedforward)
  actuators: [4, 5]
  # Critically damped at ω = 60 rad/s on the axis inertias of robots/spider4 (I_φ 0.80, I_ψ 0.25 kg·m²):
  # kp = I ω², kd = 2 I ω.
  kp: [2880.0, 900.0]
  kd: [96.0, 30.0]
  # The PD has no integral to back-calculate; a hand-over offset fades with this time constant.
  transfer_time_constant_s: 0.05
