name: nonlocal-fluidization
description: "Eq. (cr1): T_m spills from a fluid band (y > 30, lambda = 20) into the solid (lambda = 10) under a wall stress 0.06 (r = 0.6); theta decays with l_theta = 1.25, T_m with 2 l_theta = 2.5 (the paper's xi_m = 1.768 is 29% short)"
solver: gap
material:
  K: 1.0
  eta: 0.02
  rho: 0.0
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0}   # 1/tau = lambda T_m: the law of Eq. (cr1)
  meso: {r_m: 1.0, D: 1.0, f: 1.0}
  density:
    mode: frozen
    profile: {type: step, y0: 30.0, left: 1.0, right: 0.0}   # solid (rho2 = 1) below, band material above
    lambda1: {law: table, values: {0.0: 20.0, 1.0: 10.0}}     # K eps^c = K/lambda: 0.05 in the band, 0.1 in the solid
gap:
  L: 40.0
  elements: 160
  order: 1
drive:
  control: stress
  value: 0.06          # between (K eps^c)_F = 0.05 and (K eps^c)_S = 0.1: r = lambda_S sigma/K = 0.6
initial:
  eps_e: 0.0
  T_m: {type: step, y0: 30.0, left: 0.0, right: 0.5}
time:
  t_end: 120.0
  rtol: 1.0e-7
  atol: 1.0e-12
output:
  times: {count: 25}
analysis:
  decay_length: {field: T_m, side: lower, window: [3.0, 12.0]}
