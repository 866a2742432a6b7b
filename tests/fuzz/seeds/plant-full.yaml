robot: spider4
mismatch: {mass_scale: 1.05, inertia_scale: 0.95, geometry_offset_m: 0.0002, seed: 7}
friction:
  enabled: true
  viscous: [8, 8, 8, 8, 2, 0.5]
  coulomb: 30
  velocity_scale: 0.002
encoder: {resolution: [1.09e-6, 1.09e-6, 1.09e-6, 1.09e-6, 6e-6, 5.1e-5], noise_counts: 0.5, seed: 3}
brake: {damping: 600}
integrator: {substeps: 0, rk4_stiffness_target: 1.5}
watchdog_periods: 10
rest_counts_per_period: 0.5
start_pose: [0, 0, 0.6, 0, 0]
