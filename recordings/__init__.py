"""MCAP recordings of flightloop runs.

:mod:`recordings.recorder` is the recorder node: it subscribes to every topic of a run on the Zenoh
bus and writes each message, byte for byte, into an MCAP file (``log_time`` = sim time, ns;
``publish_time`` = wall time at reception, Unix ns). :mod:`recordings.reader` reads such a file back.
"""
