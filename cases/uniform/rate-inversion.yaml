name: rate-inversion
description: "Fig. 3: rate jumps 0 -> 0.5 -> -0.5 -> 0.5 /s at t = 0, 1, 3 s, 1/tau = 10 T_m, T_m = |rate| throughout (Eq. (13))"
# T_m = |rate| instantly: theta starts at rate^2 = 0.25 and an inversion leaves rate^2 unchanged, so
# theta stays exactly at its steady value f^2 rate^2 for any r_m (no large r_m needed).
solver: uniform
material:
  K: 1.0
  eta: 0.0
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0}
  meso: {r_m: 1.0}
drive:
  control: rate
  protocol: [{until: 1.0, value: 0.5}, {until: 3.0, value: -0.5}, {until: 5.0, value: 0.5}]
initial: {eps_e: 0.0, T_m: 0.5}
time: {t_end: 5.0, rtol: 1.0e-10, atol: 1.0e-14}
output:
  times: {every: 0.01}
