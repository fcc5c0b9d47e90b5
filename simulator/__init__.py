"""flightloop's engine: atmosphere, aircraft models, equations of motion, trim, the fixed-rate loop,
the sim node, message schemas, the Zenoh bus and the command line (see DESIGN.md)."""
