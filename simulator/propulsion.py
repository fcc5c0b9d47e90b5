"""Engine models: the jet's power-state lag (Stevens & Lewis) and a piston-propeller law.

**Jet power state** (Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., §3.6, the F-16
engine model): the engine's power level P (percent, 0–100; 50 = military, 100 = maximum
afterburner) follows the commanded power Pc through a first-order lag whose rate depends on the gap
and on crossing the afterburner boundary::

    Pc ≥ 50, P ≥ 50:  Ṗ = 5 (Pc − P)
    Pc ≥ 50, P < 50:  Ṗ = r(60 − P) (60 − P)      (light the burner: aim at 60 until P = 50)
    Pc < 50, P ≥ 50:  Ṗ = 5 (40 − P)              (drop out of burner: aim at 40)
    Pc < 50, P < 50:  Ṗ = r(Pc − P) (Pc − P)
    r(d) = 1.0 for d ≤ 25, 0.1 for d ≥ 50, 1.9 − 0.036 d between (1/s)

The thrust itself comes from the engine's tables at P (for the F-16: ``F16_prop.dml``).
"""

from __future__ import annotations


def _rtau(dp: float) -> float:
    if dp <= 25.0:
        return 1.0
    if dp >= 50.0:
        return 0.1
    return 1.9 - 0.036 * dp


def power_rate(power_pct: float, command_pct: float) -> float:
    """Ṗ, percent/s, of the Stevens & Lewis power state at ``power_pct`` commanded to ``command_pct``."""
    if command_pct >= 50.0:
        if power_pct >= 50.0:
            return 5.0 * (command_pct - power_pct)
        gap = 60.0 - power_pct
        return _rtau(gap) * gap
    if power_pct >= 50.0:
        return 5.0 * (40.0 - power_pct)
    gap = command_pct - power_pct
    return _rtau(gap) * gap
