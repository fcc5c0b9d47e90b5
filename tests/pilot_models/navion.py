"""Navion short-period pitch attitude per pitch command (positive sense: nose-up command, nose-up θ).

Short-period approximation (Nelson, Flight Stability and Automatic Control, 2nd ed., ch. 4) with the
Navion's dimensional derivatives from REFERENCES.md (sea level, u0 = 176 ft/s): Zα = u0·Zw, Mα = u0·Mw,
Mα̇ = u0·Mẇ, Mq; Mδe = −11.88 1/s², Zδe = −28.14 ft/s² from Cmδe −0.923, CLδe 0.355, q̄ = 36.8 lb/ft²,
S = 184 ft², c̄ = 5.7 ft, Iy = 3000 slug·ft², m = 85.5 slug. Its poles, −2.48 ± 2.60j, are the short
period of REFERENCES.md. The degraded aircraft has the same numerator, the short period at ζ = 0.25 and
0.15 s of added delay (the issue's "added delay 0.1–0.2 s and reduced short-period damping").
"""

import numpy as np

U0 = 176.0
Z_ALPHA, M_ALPHA, M_ALPHA_DOT, M_Q = -2.02 * U0, -0.05 * U0, -0.0051 * U0, -2.05
M_DELTA, Z_DELTA = -11.88, -28.14
NUM = (-(M_DELTA + M_ALPHA_DOT * Z_DELTA / U0), -(M_ALPHA * Z_DELTA - M_DELTA * Z_ALPHA) / U0)
_B, _C = -(M_Q + M_ALPHA_DOT + Z_ALPHA / U0), Z_ALPHA * M_Q / U0 - M_ALPHA
GOOD = (NUM, (1.0, _B, _C, 0.0))
DEGRADED_ZETA, DEGRADED_DELAY_S = 0.25, 0.15
DEGRADED = (NUM, (1.0, 2 * DEGRADED_ZETA * np.sqrt(_C), _C, 0.0))
