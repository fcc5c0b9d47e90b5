"""Motion cueing: Stewart-platform geometry and kinematics, washout algorithms, cueing metrics.

A plain numerical library (arrays in, arrays out; no I/O, no bus, no knowledge of the airframe).
Its content arrives with the motion-cueing issue; the walking skeleton flies without a platform.
"""
