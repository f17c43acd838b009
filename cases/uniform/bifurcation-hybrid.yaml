name: bifurcation-hybrid
description: "Fig. 5 with the hybrid tau (lambda1 = 10, T0 = 0.1): flow curve minimum 10.2 Pa; sigma_f = 10.5 Pa flows at 47.91/s, 9.5 Pa comes to rest"
solver: uniform
material:
  K: 100.0
  eta: 0.01
  corotational: false
  relaxation: {law: hybrid, lambda1: 10.0, T0: 0.1}
  meso: {r_m: 0.1}
drive: {control: stress, value: 10.5, initial_value: 11.0}
initial: {critical: true}
time: {t_end: 3000.0, rtol: 1.0e-9, atol: 1.0e-14}
output:
  times: {log: {from: 1.0e-4, count: 200}}
sweep:
  drive.value: [9.5, 10.5]
