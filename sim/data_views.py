"""Numpy views of a MuJoCo data's arrays, kept for the readers of every tick.

MuJoCo's Python bindings make a new array object at every attribute access (``data.qpos``: about a microsecond
inside the loop). The arrays are views of the data's own buffers, whose sizes never change, so they stay valid as
long as the data: a per-tick reader keeps them and makes them again only when it is handed another data.
"""

from __future__ import annotations

import operator

import mujoco
import numpy as np

__all__ = ["DataViews"]


class DataViews:
    """The views of the named arrays of the last data seen.

    Args:
        names: attributes of ``mujoco.MjData``, dotted for nested ones (``"warning.number"``).
    """

    def __init__(self, *names: str) -> None:
        if not names:
            raise ValueError("DataViews needs at least one array name")
        getter = operator.attrgetter(*names)
        self._get = getter if len(names) > 1 else (lambda data: (getter(data),))
        self._data: mujoco.MjData | None = None
        self._views: tuple[np.ndarray, ...] = ()

    def of(self, data: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """The views of ``data``'s arrays, in the order of the names (made again for another data)."""
        if data is not self._data:
            self._views, self._data = self._get(data), data
        return self._views
