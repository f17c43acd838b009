name: shear-band-width
description: "Fig. 7: a homogeneous hybrid material banding under rate control; sigma stays at sigma* = 0.12061 and the band rate at gamma_dot_F = 0.6401 while d = V/(2 gamma_dot_F) grows with V until the band fills the gap"
solver: gap
material:
  K: 1.0
  eta: 0.02
  rho: 0.0
  corotational: false
  relaxation: {law: hybrid, lambda1: 10.0, T0: 0.05}
  meso: {r_m: 1.0, D: 1.0, f: 1.0}
gap:
  L: 100.0
  elements: 200
  order: 1
drive:
  control: rate
  value: 40.0
initial:
  eps_e: 0.0
  # seed: a fluidised layer at the moving wall (T_m = 1 over the top ~5 healing lengths), solid below
  T_m: {type: tanh, y0: 95.0, left: 0.0, right: 1.0, width: 1.0}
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
  # 2 gamma_dot_F L = 128: banded below, homogeneous above. 2 gamma_dot_min L = 100 < V < 128 is the
  # metastable range: the homogeneous branch is stable there too (start-up from rest stays homogeneous).
  drive.value: [6.0, 12.0, 24.0, 40.0, 64.0, 80.0, 96.0, 112.0, 144.0, 192.0]
