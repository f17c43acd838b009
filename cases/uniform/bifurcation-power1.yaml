name: bifurcation-power1
description: "Fig. 5 left: viscosity bifurcation under stress control, 1/tau = 10 T_m, K = 100 Pa, threshold K eps_c = 10 Pa, from sigma_i = 11 Pa"
solver: uniform
material:
  K: 100.0
  eta: 0.01
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0}
  meso: {r_m: 0.1}
drive: {control: stress, value: 9.5, initial_value: 11.0}
initial: {critical: true}
time: {t_end: 3000.0, rtol: 1.0e-9, atol: 1.0e-14}
output:
  times: {log: {from: 1.0e-4, count: 200}}
sweep:
  drive.value: [9.5, 10.5]
