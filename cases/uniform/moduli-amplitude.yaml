name: moduli-amplitude
description: "G', G'' vs strain amplitude (the paper's figure of Eq. (60)), 1/tau = 2 T_m, K = 100 Pa, eta omega = 6 Pa, r_m = 0.001 (time domain vs Eq. (60))"
# rate = A cos(omega t): strain amplitude gamma0 = A/omega, rms strain = A/(omega sqrt 2) = T_m(0)/omega;
# T_m starts at its cycle-averaged steady value <T_m^2> = A^2/2 (omega >> r_m).
solver: uniform
material:
  K: 100.0
  eta: 6.0
  corotational: false
  relaxation: {law: power, n: 1.0, lambda: 2.0}
  meso: {r_m: 0.001}
drive:
  control: rate
  oscillation: {amplitude: 0.7071067811865476, omega: 1.0, periods: 20}
initial: {eps_e: 0.0, T_m: 0.5}
time: {rtol: 1.0e-9, atol: 1.0e-13}
output:
  times: {count: 1280}
analysis:
  moduli: {periods: 4}
sweep:
  drive.oscillation.amplitude: [0.07071067811865476, 0.2828427124746190, 0.7071067811865476, 1.4142135623730951, 2.8284271247461903]
  initial.T_m: [0.05, 0.2, 0.5, 1.0, 2.0]
  zip: true
