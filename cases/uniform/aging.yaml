name: aging
description: "Eq. (40)-(41): aging at rest, T_m^2/T_i^2 = 1/(1 + r_m T_i^2/T_1^2 t) with K = K0[1 + Delta exp(-alpha T_m^2/T_1^2)]"
solver: uniform
material:
  K: 1.0
  eta: 0.01
  corotational: false
  elasticity: {law: aging, Delta: 1.0, alpha: 1.0, T1: 1.0}
  relaxation: {law: power, n: 1.0, lambda: 1.0}
  meso: {r_m: 1.0, T1: 1.0}
drive: {control: rate, value: 0.0}
initial: {eps_e: 0.01, T_m: 0.01}
time: {t_end: 1.0e5, rtol: 1.0e-9, atol: 1.0e-16}
output:
  times: {log: {from: 1.0e-2, count: 120}}
