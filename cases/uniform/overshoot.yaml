name: overshoot
description: "Fig. 4: thixotropic overshoot (T_m(0) = 1/s) and undershoot (T_m(0) = 4/s) after a rate jump to 2/s, 1/tau = 10 T_m, r_m = 3/s"
solver: uniform
material:
  K: 1.0
  eta: 0.0
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0}
  meso: {r_m: 3.0, f: 1.0}
drive: {control: rate, value: 2.0}
initial: {eps_e: 0.1, T_m: 1.0}
time: {t_end: 3.0, rtol: 1.0e-10, atol: 1.0e-13}
output:
  times: {count: 600}
sweep:
  initial.T_m: [1.0, 4.0]
