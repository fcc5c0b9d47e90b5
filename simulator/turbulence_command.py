"""The sim's continuous turbulence, switched live by the run-control command ``turbulence``.

The command (:class:`~simulator.messages.TurbulenceRequest`: severity none, light, moderate or severe,
and optionally the model) is answered in Zenoh's thread, which builds the new generator and hands it to
the loop; the loop swaps it in at the start of its next tick (:meth:`TurbulenceSwitch.apply`), so the
air's motion is only ever stepped by the loop's thread. A generator switched in at tick k is seeded from
the run's seed and k (:func:`switch_seed`): the same run, seed and switch ticks give the same gusts, bit
for bit. The new generator starts from a draw of its stationary distribution (a step in the gusts at
the switch, as between two recorded turbulence levels).
"""

from __future__ import annotations

import threading

import numpy as np

from simulator.bus import CommandHandler
from simulator.messages import CommandReply, TurbulenceRequest
from simulator.turbulence import Turbulence, TurbulenceConfig


def switch_seed(seed: int, tick: int) -> int:
    """The seed of a generator switched in at ``tick`` of a run seeded ``seed`` (a 63-bit integer)."""
    return int(np.random.SeedSequence([seed, tick]).generate_state(2, np.uint64)[0] >> np.uint64(1))


class TurbulenceSwitch:
    """The run's turbulence generator (None: still air besides the mean wind) and its live switch.

    ``wingspan_m`` (m) and ``dt_s`` (s, the loop's tick) configure every generator; the first one is
    ``severity``/``model`` seeded with ``seed`` itself.
    """

    def __init__(self, wingspan_m: float, dt_s: float, severity: str, model: str, seed: int) -> None:
        self.wingspan_m, self.dt_s, self.seed = wingspan_m, dt_s, seed
        self.severity, self.model = severity, model
        self.generator = self._make(severity, model)
        if self.generator is not None:
            self.generator.reset(seed)
        self._pending: tuple[str, str, Turbulence | None] | None = None
        self._lock = threading.Lock()

    def config_for(self, severity: str, model: str) -> TurbulenceConfig | None:
        """The configuration of this run's generators of ``severity`` and ``model`` (None: 'none')."""
        if severity == "none":
            return None
        return TurbulenceConfig(self.wingspan_m, self.dt_s, model, severity)  # type: ignore[arg-type]

    @property
    def config(self) -> TurbulenceConfig | None:
        """The present generator's configuration (None: none)."""
        return None if self.generator is None else self.generator.config

    def _make(self, severity: str, model: str) -> Turbulence | None:
        config = self.config_for(severity, model)
        return None if config is None else Turbulence(config, seed=self.seed)

    def _request(self, request: TurbulenceRequest | None) -> CommandReply:
        if request is None:
            raise ValueError('needs a request: {"severity": "none" | "light" | "moderate" | "severe"}')
        model = request.model or self.model
        generator = self._make(request.severity, model)
        with self._lock:
            self._pending = (request.severity, model, generator)
        return CommandReply(ok=True, turbulence=request.severity)

    def handler(self) -> CommandHandler:
        """The ``turbulence`` command's handler, for :func:`simulator.bus.serve_commands`."""
        return self._request

    def apply(self, tick: int) -> str | None:
        """Swap in a requested generator at the start of ``tick`` (loop thread); returns what changed
        (for the run's Event), or None when nothing was requested."""
        if self._pending is None:
            return None
        with self._lock:
            severity, model, generator, self._pending = (*self._pending, None)
        if generator is not None:
            generator.reset(switch_seed(self.seed, tick))
        self.severity, self.model, self.generator = severity, model, generator
        return f"turbulence {severity}" + ("" if severity == "none" else f" ({model})")
