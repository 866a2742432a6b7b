# ARROW, PID with regularisation (eq. 36-44) and back-calculation anti-windup (eq. 45), no
# feedforward. Same feedback as pidff.yaml so that the two laws differ only by eq. 46's
# feedforward, as in the paper's comparison.
#
# Gains of Table 2 (Saied et al.), except k_awp of the parallel module:
#   Table 2 gives k_AWP = 0.00166. Read with eq. 45 as printed, the integral receives
#   K_I T_s K_AWP ΔΓ per sample = 20425584.8 · 2e-4 · 0.00166 = 6.78 × the excess, and since
#   the excess is the previous sample's, the integral under saturation obeys
#   Γ_I(k) ≈ (1 − 6.78) Γ_I(k−1) + const: it diverges (the loader refuses any value >= 2).
#   Tuned with Åström & Hägglund's rule for the tracking time constant, T_t = √(T_i T_d):
#   T_i = K_P/K_I = 0.287 s, T_d = K_D/K_P = 1.38 ms → T_t = 19.9 ms, i.e. a per-sample
#   correction T_s/T_t = 0.01 → k_awp = 0.01 / (K_I T_s) = 2.45e-6 m/N.
#   Table 2's value also reads as a per-sample gain on ΔΓ outside K_I T_s (k_awp_reading:
#   per_sample; Γ_I += K_I T_s q̃ + K_AWP ΔΓ), stable, with a tracking time T_s / K_AWP = 0.12 s.
#   Measured (test_closed_loop_arrow, ArrowLoop.WhereTheCommandsSaturate...): on the pyramid no
#   command saturates, so Table 3 is the same to every digit under either; on a motion beyond the
#   2500 N motors PIDFF's joint RMSE is 8.66 cm with Table 2's value read per sample and 4.18 mm
#   with the tuned one (without anti-windup the integral winds up into a safe stop). The tuned
#   value stays.
#   The turntable's Table 2 value (K_I T_s K_AWP = 5.5e-8) is stable and kept as published.
robot: arrow
law: pid
# T_s of eq. 35 (5 kHz, sec. 5.1); 0 would mean the robot's period.
sample_period_s: 0.0002
# Velocity estimate: backward difference at T_s through a first-order low-pass at this cutoff
# (see VelocityEstimator). 1 kHz keeps the 0.1 µm encoder counts from dithering K_D·q̃̇
# (one count per sample is 0.5 mm/s, 4 N through K_D) at 11° of phase at 100 Hz.
velocity_filter_cutoff_hz: 1000.0
groups:
  parallel_module:           # the six linear motors q1..q6 (N, m)
    actuators: [0, 1, 2, 3, 4, 5]
    kp: 5860796.8            # Table 2
    kd: 8070.24              # Table 2
    ki: 20425584.8           # Table 2
    k_awp: 2.45e-6           # tuned, see above (Table 2: 0.00166)
  turntable:                 # the two turntable motors (N·m, rad)
    actuators: [6, 7]
    kp: 5550.0               # Table 2
    kd: 25.9                 # Table 2
    ki: 7400.0               # Table 2
    k_awp: 0.000037          # Table 2
