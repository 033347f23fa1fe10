"""The constraint-family interface: every family returns rows over the whole decision vector X (5).

* inequality families: ``(C, lower, upper)`` with lower <= C X <= upper (infinite entries allowed);
* equality families: ``(A, b, b)`` with A X = b.

All positions are relative to the current support foot (see :class:`planner.problem.UpdateData`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..config import NmpcConfig
from ..prediction import PredictionMatrices
from ..problem import DecisionLayout, UpdateData

__all__ = ["ConstraintFamily", "Rows"]

Rows = tuple[np.ndarray, np.ndarray, np.ndarray]
"""(C, lower, upper) of a family; (A, b, b) for an equality."""


class ConstraintFamily(ABC):
    """A family of constraint rows."""

    #: 'inequality' or 'equality'.
    kind: str = "inequality"
    #: True when the row matrix C never changes (only the bounds do): the assembler copies it once.
    constant_matrix: bool = True

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, config: NmpcConfig) -> None:
        self.layout = layout
        self.prediction = prediction
        self.config = config

    @property
    @abstractmethod
    def num_rows(self) -> int:
        """Number of rows (constant for a configuration, so the QP dimensions do not change)."""

    @property
    def depends_on_iterate(self) -> bool:
        """True when the rows change inside the SQP loop (linearised constraints)."""
        return False

    @abstractmethod
    def rows(self, data: UpdateData, x0: np.ndarray) -> Rows:
        """(C, lower, upper) rows of the family at iterate x0."""

    def _zeros(self) -> np.ndarray:
        return np.zeros((self.num_rows, self.layout.size))

    def rows_matrix(self) -> np.ndarray:
        """The constant row matrix C (families with ``constant_matrix``)."""
        if not self.constant_matrix:
            raise ValueError(f"{type(self).__name__} has no constant row matrix")
        return self._c  # type: ignore[attr-defined]
