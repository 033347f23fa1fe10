"""The common scenario type: what every scenario of the registry (:mod:`scenarios.registry`) has.

It lives apart from the registry so that the modules defining scenarios (:mod:`scenarios.ipf`) can subclass it
while the registry imports them to build :data:`scenarios.registry.SCENARIOS`.
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.push import Push


@dataclass(frozen=True)
class Scenario:
    """What every scenario has.

    Attributes:
        name: the command-line name.
        description: one line for ``--help``.
        duration_s: default simulated time [s].
        feet: ``finite`` or ``point``.
        push: the push it applies unless told otherwise (None: none).
    """

    name: str
    description: str
    duration_s: float = 10.0
    feet: str = "finite"
    push: Push | None = None
