name: shear-wave
description: "Eq. (62): an oscillating wall sends a damped elastic shear wave into a material with a steady tau = 1 (c = sqrt(K/2 rho) = 1); decay length 1/Im q of the telegraph equation (-> 2 c tau for omega tau >> 1), phase speed omega/Re q"
solver: gap
material:
  K: 2.0
  eta: 0.0
  rho: 1.0
  corotational: false
  relaxation: {law: constant, tau: 1.0}   # a steady background 1/tau = lambda1 T_m (Eq. (62): tau = 1/(lambda1 T_m))
  meso: {r_m: 1.0, D: 0.0, f: 1.0}
gap:
  L: 16.0
  elements: 240
  order: 2
drive:
  control: rate
  oscillation: {amplitude: 0.01, omega: 2.0, phase: -1.5707963267948966, periods: 16}
  initial_value: 0.0
initial:
  eps_e: 0.0
time:
  rtol: 1.0e-6
  atol: 1.0e-8
  # theta = T_m^2 ~ 1e-7 here (f*V/(2L))^2: its own absolute tolerance resolves T_m (QA 8a: 4e-4 off
  # with atol alone); the wave numbers are unchanged to 6 digits, +2-38 % steps
  atol_theta: 1.0e-15
output:
  times: {count: 513}   # 513 equal intervals (514 frames incl. t = 0): about 32 per period
  vtu: false
analysis:
  wave: {field: v, periods: 2.0, window: [8.0, 16.0]}
sweep:
  drive.oscillation.omega: [0.5, 1.0, 2.0, 4.0, 8.0]
