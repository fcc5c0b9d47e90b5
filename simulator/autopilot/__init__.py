"""Autopilots and flight-control laws: discrete control elements, laws designed from the aircraft's
own linearisation, and the aircraft's reference laws (the F-16's from its DAVE-ML files).

Every law the loop can fly implements :class:`simulator.autopilot.law.ControlLaw`.
"""
