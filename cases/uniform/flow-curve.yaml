name: flow-curve
description: "Fig. 1: steady flow curve sigma = K eps_c + eta rate, hybrid tau (lambda1 = 4e-6, T0 = 1e-5), K = 1e7 Pa, co-rotational"
solver: uniform
material:
  K: 1.0e7
  eta: 0.05
  corotational: true
  relaxation: {law: hybrid, lambda1: 4.0e-6, T0: 1.0e-5}
  meso: {r_m: 1.0, f: 1.0}
drive: {control: rate, value: 1.0}
flow_curve:
  rates: {log: {from: 1.0e-8, count: 141}}
  to: 1.0e6
  method: steady
time: {t_end: 1.0}
