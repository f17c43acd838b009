name: polymer-jump
description: "Fig. 2: polymer rate jumps, tau = 1 s, rate tau 0.1 -> 0.2 and -> 2 (the two sweep points; the second shows the rotation of Eq. (14)), co-rotational"
solver: uniform
material:
  K: 1.0
  eta: 0.0
  corotational: true
  relaxation: {law: constant, tau: 1.0}
  meso: {r_m: 1.0}
drive: {control: rate, value: 0.2, initial_value: 0.1}
initial: {critical: true}
time: {t_end: 10.0, rtol: 1.0e-11, atol: 1.0e-14}
output:
  times: {count: 400}
sweep:
  drive.value: [0.2, 2.0]
