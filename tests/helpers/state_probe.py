"""A bus node for tests: collects the seq and t_ns of every State of a run until the run ends.

``python -m tests.helpers.state_probe ENDPOINT RUN`` joins the run as node ``probe`` and, after the
sim's ``run_ended`` event (or 60 s), prints one JSON line: ``{"seq": [...], "t_ns": [...]}``.
"""

from __future__ import annotations

import json
import sys
import threading

from simulator import bus, messages


def main(endpoint: str, run: str) -> None:
    session = bus.open_session(endpoint)
    seqs: list[int] = []
    times: list[int] = []
    ended = threading.Event()

    def on_sample(sample) -> None:
        # One subscriber for the whole run: Zenoh runs each subscriber's callbacks on a thread of
        # its own, so only one subscriber sees the sim's messages in the order they were published.
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        payload = sample.payload.to_bytes()
        if topic == "state":
            stamp = messages.stamp_of(payload)
            seqs.append(stamp.seq)
            times.append(stamp.t_ns)
        elif topic == "events" and messages.decode(payload, messages.Event).kind == messages.RUN_ENDED:
            ended.set()

    subscriber = session.declare_subscriber(bus.key(run, "**"), on_sample)
    token = bus.announce(session, run, "probe")
    ended.wait(60.0)
    print(json.dumps({"seq": seqs, "t_ns": times, "ended": ended.is_set()}), flush=True)
    token.undeclare()
    subscriber.undeclare()
    session.close()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
