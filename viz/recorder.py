"""A thin writer of one ``.rrd`` file: static shapes, and time-varying content sent as columns.

Every time-varying quantity goes through ``send_columns`` (thousands of samples cost about a millisecond, a
per-sample ``log`` about 50 us), so recording costs a small fraction of the run time. Times are seconds of
simulated time on the timeline :data:`viz.entities.TIMELINE`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from viz.entities import APP_ID, TIMELINE
from viz.style import DEFAULT_RECORDING_STYLE, RecordingStyle, Rgba, rgba8


class Recorder:
    """Writes one recording to ``path`` (its folder is created), with ``blueprint`` as the default layout.

    Use it as a context manager, or call :meth:`close`.
    """

    def __init__(self, path: Path | str, blueprint: rrb.Blueprint | None = None,
                 style: RecordingStyle = DEFAULT_RECORDING_STYLE) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.style = style
        self.stream = rr.RecordingStream(APP_ID)
        self.stream.save(str(self.path), default_blueprint=blueprint)
        self._closed = False

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _index(self, times: np.ndarray) -> list[rr.TimeColumn]:
        return [rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=float))]

    # -- static content ---------------------------------------------------------------------------------------
    def static(self, entity: str, archetype: Any) -> None:
        """Log a static archetype (a shape, a transform, a legend)."""
        self.stream.log(entity, archetype, static=True)

    def static_boxes(self, entity: str, centers: np.ndarray, half_sizes: np.ndarray, rgba: Rgba) -> None:
        """Static solid boxes (centres and half sizes in m)."""
        self.static(entity, rr.Boxes3D(centers=np.atleast_2d(centers), half_sizes=np.atleast_2d(half_sizes),
                                       colors=[rgba8(rgba)], fill_mode="solid"))

    def legend(self, entity: str, name: str, rgba: Rgba | None = None) -> None:
        """Static legend name (and colour) of a time series."""
        colors = None if rgba is None else [rgba8(rgba)]
        self.static(entity, rr.SeriesLines(names=[name], colors=colors))

    # -- time-varying content, as columns ---------------------------------------------------------------------
    def series(self, entity: str, times: np.ndarray, values: np.ndarray, name: str | None = None,
               rgba: Rgba | None = None) -> None:
        """A scalar time series (non-finite samples are dropped); optional legend name and colour."""
        times = np.asarray(times, dtype=float).ravel()
        values = np.asarray(values, dtype=float).ravel()
        if times.shape != values.shape:
            raise ValueError(f"series {entity!r}: {times.size} times but {values.size} values")
        keep = np.isfinite(values) & np.isfinite(times)
        if not np.any(keep):
            return
        if name is not None:
            self.legend(entity, name, rgba)
        self.stream.send_columns(entity, indexes=self._index(times[keep]),
                                 columns=rr.Scalars.columns(scalars=values[keep]))

    def points_series(self, entity: str, times: np.ndarray, positions: np.ndarray, rgba: Rgba,
                      radius: float | None = None) -> None:
        """One 3-D point per time (rows of ``positions``, m); rows with NaN draw nothing."""
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        if positions.shape[0] != np.size(times):
            raise ValueError(f"{entity!r}: {np.size(times)} times but {positions.shape[0]} positions")
        if positions.shape[0] == 0:
            return
        finite = np.all(np.isfinite(positions), axis=1)
        r = self.style.point_radius_m if radius is None else radius
        self.static(entity, rr.Points3D.from_fields(colors=[rgba8(rgba)], radii=[r]))
        self.stream.send_columns(entity, indexes=self._index(times),
                                 columns=rr.Points3D.columns(positions=positions[finite]).partition(finite.astype(int)))

    def growing_points(self, entity: str, times: np.ndarray, positions: np.ndarray, rgba: Rgba) -> None:
        """Points that accumulate: from ``times[i]`` on, the first i + 1 rows of ``positions`` (m) are shown."""
        count = positions.shape[0]
        if count == 0:
            return
        self.static(entity, rr.Points3D.from_fields(colors=[rgba8(rgba)], radii=[self.style.point_radius_m]))
        shown = np.concatenate([positions[: i + 1] for i in range(count)])
        self.stream.send_columns(entity, indexes=self._index(times),
                                 columns=rr.Points3D.columns(positions=shown).partition(np.arange(1, count + 1)))

    def strips_series(self, entity: str, times: np.ndarray, strips: Sequence[Sequence[np.ndarray]], rgba: Rgba,
                      radius: float | None = None) -> None:
        """A list of line strips per time (``strips[i]``: the strips shown from ``times[i]`` on)."""
        if len(strips) != np.size(times):
            raise ValueError(f"{entity!r}: {np.size(times)} times but {len(strips)} lists of strips")
        if len(strips) == 0:
            return
        lengths = [len(group) for group in strips]
        flat: Any = [np.asarray(strip, dtype=float) for group in strips for strip in group]
        if flat and all(strip.shape == flat[0].shape for strip in flat):
            flat = np.stack(flat)  # one (k, points, 3) array takes rerun's fast conversion path
        r = self.style.line_radius_m if radius is None else radius
        self.static(entity, rr.LineStrips3D.from_fields(colors=[rgba8(rgba)], radii=[r]))
        self.stream.send_columns(entity, indexes=self._index(times),
                                 columns=rr.LineStrips3D.columns(strips=flat).partition(lengths))

    def boxes_series(self, entity: str, times: np.ndarray, centers: Sequence[np.ndarray],
                     half_size: Sequence[float], rgba: Rgba) -> None:
        """Solid boxes of one ``half_size`` (m) per time (``centers[i]``: (k_i, 3) shown from ``times[i]`` on)."""
        if len(centers) != np.size(times):
            raise ValueError(f"{entity!r}: {np.size(times)} times but {len(centers)} lists of box centres")
        if len(centers) == 0:
            return
        flat = np.concatenate([np.asarray(c, dtype=float).reshape(-1, 3) for c in centers])
        self.static(entity, rr.Boxes3D.from_fields(half_sizes=[half_size], colors=[rgba8(rgba)], fill_mode="solid"))
        self.stream.send_columns(entity, indexes=self._index(times),
                                 columns=rr.Boxes3D.columns(centers=flat).partition([len(c) for c in centers]))

    def arrows_series(self, entity: str, times: np.ndarray, origins: np.ndarray, vectors: np.ndarray,
                      active: np.ndarray, rgba: Rgba) -> None:
        """An arrow per time while ``active`` (origins and vectors in m), nothing otherwise."""
        active = np.asarray(active, dtype=bool)
        if not np.any(active):
            return
        self.static(entity, rr.Arrows3D.from_fields(colors=[rgba8(rgba)]))
        columns = rr.Arrows3D.columns(origins=origins[active], vectors=vectors[active]).partition(active.astype(int))
        self.stream.send_columns(entity, indexes=self._index(times), columns=columns)

    def transform_series(self, entity: str, times: np.ndarray, translations: np.ndarray,
                         quats_xyzw: np.ndarray) -> None:
        """Poses of an entity (translation m, quaternion x, y, z, w)."""
        self.stream.send_columns(entity, indexes=self._index(times),
                                 columns=rr.Transform3D.columns(translation=np.asarray(translations, dtype=float),
                                                                quaternion=np.asarray(quats_xyzw, dtype=float)))

    def text_series(self, entity: str, times: Sequence[float], texts: Sequence[str], levels: Sequence[str]) -> None:
        """Text log entries (status changes, failures)."""
        if len(times) == 0:
            return
        self.stream.send_columns(entity, indexes=self._index(np.asarray(times, dtype=float)),
                                 columns=rr.TextLog.columns(text=list(texts), level=list(levels)))

    # -- finish -----------------------------------------------------------------------------------------------
    def close(self) -> Path:
        """Flush and close the file; returns its path."""
        if not self._closed:
            self.stream.flush()
            self.stream.disconnect()
            self._closed = True
        return self.path
