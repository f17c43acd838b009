name: stress-jump
description: "Eq. (39): stress jump 11 -> 5 Pa from the critical state; after the fast stage (20 tau*) eps/eps_c = rate/rate_i = 5/11"
solver: uniform
material:
  K: 100.0
  eta: 0.01
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 10.0}
  meso: {r_m: 0.1}
drive: {control: stress, value: 5.0, initial_value: 11.0}
initial: {critical: true}
# 1/tau* = lambda1 rate_i + K/eta = 1000 + 10000 /s; 20 tau* = 1.81818e-3 s
time: {t_end: 0.0018181818181818182, rtol: 1.0e-10, atol: 1.0e-14}
output:
  times: {log: {from: 1.0e-7, count: 80}}
