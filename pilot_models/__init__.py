"""Pilot models: scripted pilots, synthetic human-pilot models, tracking tasks, perception, HQ criteria.

A plain numerical library (arrays in, arrays out; no I/O, no bus). Its content arrives with the
pilot-models issue; in the walking skeleton the sim holds trim unless pilot input arrives on the bus.
"""
