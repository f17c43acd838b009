name: creep-banding
description: "viscosity bifurcation in space (Sec. Viscosity Bifurcation across a gap): K eps^c = K/lambda falls from 0.1 (y = 0) to 0.05 (y = L); under a wall stress 0.07 the part with K eps^c < 0.07 flows at (sigma - K/lambda)/eta, the rest comes to rest"
solver: gap
material:
  K: 1.0
  eta: 0.02
  rho: 0.0
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0}
  meso: {r_m: 1.0, D: 1.0, f: 1.0}
  density:
    mode: frozen
    profile: {type: table, y: [0.0, 100.0], value: [1.0, 0.0]}   # structure density falls across the gap
    lambda1: {law: table, values: {0.0: 20.0, 1.0: 10.0}}        # lambda(y) = 10 (1 + y/L)
gap:
  L: 100.0
  elements: 200
  order: 1
drive:
  control: stress
  value: 0.07          # K eps^c(y_c) = 0.07 at y_c = 42.86: flows above, rests below
initial:
  eps_e: 0.0
  T_m: 0.5             # pre-sheared: every point starts fluid
time:
  t_end: 300.0
  rtol: 1.0e-7
  atol: 1.0e-12
output:
  times: {count: 31}
analysis:
  band_width: {threshold: 0.5}
