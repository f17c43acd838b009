name: density-band
description: "Mobile structure density (MODEL.md 2.6): the S1 hybrid material with a double-well w0(rho2) and K(rho2); a sheared, structure-poor layer forms at the moving wall by demixing; mass is conserved, mu2 uniform when stationary (Eq. (26a))"
solver: gap
material:
  K: 1.0
  eta: 0.02
  rho: 0.0
  corotational: false
  relaxation: {law: hybrid, lambda1: 10.0, T0: 0.05}
  meso: {r_m: 1.0, D: 1.0, f: 1.0}
  density:
    mode: mobile
    # initial rho2: mean ~1.2, a structure-poor seed at the moving wall
    profile: {type: tanh, y0: 17.0, left: 1.3, right: 0.7, width: 1.0}
    K: {law: linear, slope: 1.0}
    M: 5.0
    k_rho: 0.1
    w0: {type: double_well, b: 0.1, rho_a: 0.5, rho_b: 1.5}
gap:
  L: 20.0
  elements: 80
  order: 1
drive:
  control: rate
  value: 8.0
initial:
  eps_e: 0.0
  T_m: {type: tanh, y0: 18.0, left: 0.0, right: 1.0, width: 1.0}
time:
  t_end: 400.0
  rtol: 1.0e-6
  atol: 1.0e-9
output:
  times: {count: 41}
  vtu: true
analysis:
  band_width: {threshold: 0.5}
sweep:
  drive.value: [2.0, 4.0, 8.0, 12.0, 16.0, 24.0]
