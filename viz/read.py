"""Reading a recording back without a viewer (tests, scripts): entities, scalar series, points, strips, arrows,
and static components (legend names and colours)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from viz.entities import TIMELINE


def _chunks(path: Path | str) -> list[Any]:
    from rerun.chunk import RrdReader

    return list(RrdReader(str(path)).stream().to_chunks())


def _entity(entity: str) -> str:
    return entity if entity.startswith("/") else f"/{entity}"


def _times_of(batch: Any) -> np.ndarray:
    return np.asarray(batch.column(TIMELINE).cast("int64").to_numpy(zero_copy_only=False), dtype=float) * 1e-9


def _batches(path: Path | str, entity: str, column: str, timed: bool) -> Iterator[Any]:
    """The record batches of ``entity`` that hold ``column``: those on the timeline (``timed``) or the static ones."""
    wanted = _entity(entity)
    for chunk in _chunks(path):
        if chunk.entity_path != wanted:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if column in names and (TIMELINE in names) == timed:
            yield batch


def _rows(path: Path | str, entity: str, column: str) -> list[tuple[float, Any]]:
    """(time s, value) of every timed row of ``column`` of ``entity``, sorted by time (stable)."""
    rows: list[tuple[float, Any]] = []
    for batch in _batches(path, entity, column, timed=True):
        rows += list(zip(_times_of(batch).tolist(), batch.column(column).to_pylist()))
    if not rows:
        raise KeyError(f"no {column} of {entity!r} in {path}")
    rows.sort(key=lambda row: row[0])
    return rows


def recording_entities(path: Path | str) -> set[str]:
    """Entity paths (without the leading '/') present in a recording."""
    return {chunk.entity_path.lstrip("/") for chunk in _chunks(path)}


def has_blueprint(path: Path | str) -> bool:
    """Whether the recording stores a default blueprint (viewer layout)."""
    from rerun.chunk import RrdReader

    return bool(RrdReader(str(path)).blueprints())


def read_scalar_series(path: Path | str, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """A scalar time series: (times s, values).

    Raises:
        KeyError: the recording has no such series.
    """
    rows = _rows(path, entity, "Scalars:scalars")
    return np.array([r[0] for r in rows]), np.array([r[1][0] if r[1] else np.nan for r in rows], dtype=float)


def read_points_series(path: Path | str, entity: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """A Points3D entity: (times s, one (k, 3) position array per time)."""
    rows = _rows(path, entity, "Points3D:positions")
    return np.array([r[0] for r in rows]), [np.asarray(r[1] or [], dtype=float).reshape(-1, 3) for r in rows]


def read_strips_series(path: Path | str, entity: str) -> tuple[np.ndarray, list[list[np.ndarray]]]:
    """A LineStrips3D entity: (times s, the list of (points, 3) strips of every time)."""
    rows = _rows(path, entity, "LineStrips3D:strips")
    return np.array([r[0] for r in rows]), [[np.asarray(s, dtype=float) for s in (r[1] or [])] for r in rows]


def read_arrows_series(path: Path | str, entity: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """An Arrows3D entity: (times s, one (k, 3) vector array per time)."""
    rows = _rows(path, entity, "Arrows3D:vectors")
    return np.array([r[0] for r in rows]), [np.asarray(r[1] or [], dtype=float).reshape(-1, 3) for r in rows]


def count_timed_rows(path: Path | str, entity: str, column: str) -> int:
    """Number of timed rows of ``column`` (e.g. ``Transform3D:translation``) of ``entity``."""
    return len(_rows(path, entity, column))


def read_static(path: Path | str, entity: str, column: str) -> list[Any]:
    """The last static value of ``column`` (e.g. ``SeriesLines:colors``, packed 0xRRGGBBAA) of ``entity``.

    Raises:
        KeyError: the entity has no static ``column``.
    """
    found = None
    for batch in _batches(path, entity, column, timed=False):
        values = [value for value in batch.column(column).to_pylist() if value is not None]
        found = values[-1] if values else found
    if found is None:
        raise KeyError(f"no static {column} of {entity!r} in {path}")
    return found
