name: narrow-band
description: "Eq. (cr2): a band of width W = 4 of fluid-prone material (lambda = 20) inside solid (lambda = 10) at a small wall velocity; the stress is selected by k tan(kW/2) = q (sigma = 0.05612), not by the paper's layer thickness pi xi_hat = 8.72"
solver: gap
material:
  K: 1.0
  eta: 0.005            # small: the condition holds for eta -> 0
  rho: 0.0
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0, theta_reg: 1.0e-12}   # T_m = theta (theta + 1e-12)^(-1/2): keeps d(1/tau)/d theta finite at theta = 0
  meso: {r_m: 1.0, D: 1.0, f: 1.0}
  density:
    mode: frozen
    profile: {type: band, y1: 18.0, y2: 22.0, inside: 0.0, outside: 1.0}
    lambda1: {law: table, values: {0.0: 20.0, 1.0: 10.0}}
gap:
  L: 40.0
  elements: 320
  order: 1
drive:
  control: rate
  value: 0.2            # small amplitude: T_m stays ~0.02 in the band
initial:
  eps_e: 0.0
  T_m: {type: band, y1: 18.0, y2: 22.0, inside: 0.02, outside: 0.0}
time:
  t_end: 400.0
  rtol: 1.0e-7
  atol: 1.0e-13
output:
  times: {count: 41}
analysis:
  band_width: {threshold: 0.5}
