name: polymer-jump-large
description: "Fig. 2 dashed line: polymer rate jump, tau = 1 s, rate tau 0.1 -> 2 from the critical state, co-rotational (Eq. (14))"
solver: uniform
material:
  K: 1.0
  eta: 0.0
  corotational: true
  relaxation: {law: constant, tau: 1.0}
  meso: {r_m: 1.0}
drive: {control: rate, value: 2.0, initial_value: 0.1}
initial: {critical: true}
time: {t_end: 10.0, rtol: 1.0e-11, atol: 1.0e-14}
output:
  times: {count: 400}
