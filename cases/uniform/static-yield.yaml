name: static-yield
description: "Eq. (18)-(19): quartic energy K1 = 1, K2 = 2 under a slow stress ramp; static yield at radius 0.408248, sigma_Y = 0.272166"
solver: uniform
material:
  K: 1.0
  eta: 0.01
  corotational: false
  elasticity: {law: quartic, K2: 2.0}
  relaxation: {law: power, n: 1.0, lambda: 1.0}
  meso: {r_m: 1.0}
drive:
  control: stress
  protocol: [{ramp_to: 0.4, until: 40.0}]
initial: {eps_e: 0.0, T_m: 0.0}
time: {t_end: 40.0, rtol: 1.0e-10, atol: 1.0e-14}
output:
  times: {count: 400}
