"""Motion cueing: Stewart-platform geometry and kinematics, the safety stage, washout algorithms, metrics.

A plain numerical library (arrays in, arrays out; no I/O, no bus, no knowledge of the airframe); see
``cueing/README.md`` for the modules and the provenance of the platform preset.
"""
