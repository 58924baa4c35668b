"""Bounded in-memory timeline of a run: the step records the scrubber shows, plus a compact trace.

Memory bound (documented here and in the report):

- `records`: every `StepRecord` is kept while the run has at most `max_records` steps
  (default 20,000 = 33 min at 10 Hz). The newest `full_records` (default 3,000) keep all their
  arrays; older ones drop the heavy histogram-grid window and the method's internals
  (`telemetry.method_view` becomes None; `telemetry.grid_window` becomes a
  (0, 0) array, about 9 KB saved per step). When more than `max_records` are held, the older half
  is decimated by two (every second one is dropped), so the store never holds more than
  `max_records` records: roughly 3,000 x 14 KB + 17,000 x 5 KB < 130 MB at the defaults
  (with `dwa`, whose internals add ~13 KB to each full record, < 170 MB).
  Scrubbing to a dropped step shows the nearest earlier kept step.
- `trace`: one row of `TRACE_COLUMNS` floats per step (poses, command, steering), used for the
  trails and the CSV export; at most `max_trace_rows` rows (default 200,000 = 5.5 h at 10 Hz,
  about 35 MB), decimated by two in the same way beyond that.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from typing import Any

import numpy as np

TRACE_COLUMNS: tuple[str, ...] = (
    "index", "time_s",
    "true_x_m", "true_y_m", "true_heading_rad",
    "est_x_m", "est_y_m", "est_heading_rad",
    "dr_x_m", "dr_y_m", "dr_heading_rad",
    "v_m_s", "omega_rad_s", "left_m_s", "right_m_s",
    "correction_rad", "theta_target_rad", "theta_steer_rad",
    "nn_choice", "trap_count", "collisions", "nearest_obstacle_m", "collided",
)
_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
_EMPTY_WINDOW = np.zeros((0, 0))


def trace_row(record: Any) -> np.ndarray:
    """Shape (len(TRACE_COLUMNS),): the compact numeric summary of one StepRecord."""
    tel = record.telemetry
    cmd = record.command
    true_pose = record.true_pose
    nan = math.nan
    tx, ty, th = ((true_pose.x_m, true_pose.y_m, true_pose.heading_rad)
                  if true_pose is not None else (nan, nan, nan))
    if tel is None:  # a robot session before the navigator produced telemetry
        row = np.full(len(TRACE_COLUMNS), nan)
        row[[0, 1, 2, 3, 4]] = [record.index, record.time_s, tx, ty, th]
        row[_COL["collisions"]] = record.collisions
        row[_COL["collided"]] = 1.0 if record.collided else 0.0
        return row
    dr = tel.dead_reckoning_pose
    return np.array([
        record.index, record.time_s,
        tx, ty, th,
        tel.pose.x_m, tel.pose.y_m, tel.pose.heading_rad,
        dr.x_m, dr.y_m, dr.heading_rad,
        cmd.v_m_s, cmd.omega_rad_s, cmd.left_m_s, cmd.right_m_s,
        tel.correction_rad, tel.theta_target_rad, tel.theta_steer_rad,
        tel.nn_choice, tel.trap_count, record.collisions, tel.nearest_obstacle_m,
        1.0 if record.collided else 0.0,
    ], dtype=float)


def strip_heavy(record: Any) -> Any:
    """A copy of a StepRecord without the histogram-grid window (the bulk of its memory) and
    the method's internals (DWA's trajectories are ~13 KB a step)."""
    if record.telemetry is None:
        return record
    telemetry = dataclasses.replace(record.telemetry, grid_window=_EMPTY_WINDOW,
                                    method_view=None)
    return dataclasses.replace(record, telemetry=telemetry)


class TimelineStore:
    """The run's history: `append(record)`, `record_at(index)`, `trace`, `clear()`."""

    def __init__(self, max_records: int = 20_000, full_records: int = 3_000,
                 max_trace_rows: int = 200_000) -> None:
        if not (isinstance(max_records, int) and max_records >= 2):
            raise ValueError(f"max_records: must be an integer >= 2, got {max_records!r}")
        if not (isinstance(full_records, int) and 0 <= full_records <= max_records):
            raise ValueError(f"full_records: must be an integer in 0..max_records, got {full_records!r}")
        if not (isinstance(max_trace_rows, int) and max_trace_rows >= 2):
            raise ValueError(f"max_trace_rows: must be an integer >= 2, got {max_trace_rows!r}")
        self.max_records = max_records
        self.full_records = full_records
        self.max_trace_rows = max_trace_rows
        self._records: list[Any] = []
        self._indices: list[int] = []  # step index of each kept record, ascending
        self._n_full_stripped = 0  # records [0, _n_full_stripped) have been stripped already
        self._trace = np.empty((256, len(TRACE_COLUMNS)))
        self._trace_len = 0

    # -- records ---------------------------------------------------------------------------
    def append(self, record: Any) -> None:
        """Keep one StepRecord (indices must increase)."""
        if self._indices and record.index <= self._indices[-1]:
            raise ValueError(f"record.index: must increase, got {record.index} after {self._indices[-1]}")
        self._records.append(record)
        self._indices.append(int(record.index))
        self._append_trace(trace_row(record))
        # Drop the heavy arrays of records that fell out of the newest `full_records`.
        keep_from = len(self._records) - self.full_records
        while self._n_full_stripped < keep_from:
            i = self._n_full_stripped
            self._records[i] = strip_heavy(self._records[i])
            self._n_full_stripped += 1
        if len(self._records) > self.max_records:
            self._decimate_records()

    def _decimate_records(self) -> None:
        half = len(self._records) // 2
        old_records = self._records[:half:2]
        old_indices = self._indices[:half:2]
        self._records = old_records + self._records[half:]
        self._indices = old_indices + self._indices[half:]
        self._n_full_stripped = max(0, self._n_full_stripped - (half - len(old_records)))

    def __len__(self) -> int:
        return len(self._records)

    @property
    def indices(self) -> list[int]:
        """Step indices of the kept records, ascending (a copy)."""
        return list(self._indices)

    @property
    def last(self) -> Any | None:
        return self._records[-1] if self._records else None

    @property
    def first_index(self) -> int | None:
        return self._indices[0] if self._indices else None

    @property
    def last_index(self) -> int | None:
        return self._indices[-1] if self._indices else None

    def record_at(self, index: int) -> Any:
        """The kept record for step `index`, or the nearest earlier kept one.

        Raises IndexError when the store is empty or `index` is before the first step.
        """
        if not self._records:
            raise IndexError("timeline: empty")
        pos = bisect.bisect_right(self._indices, int(index)) - 1
        if pos < 0:
            raise IndexError(f"index: {index} is before the first kept step {self._indices[0]}")
        return self._records[pos]

    def records_between(self, after_index: int | None, before_index: int) -> list[Any]:
        """Kept records with after_index < index < before_index, ascending (after_index None:
        from the first)."""
        lo = 0 if after_index is None else bisect.bisect_right(self._indices, int(after_index))
        hi = bisect.bisect_left(self._indices, int(before_index))
        return self._records[lo:hi]

    def records(self) -> list[Any]:
        return list(self._records)

    def clear(self) -> None:
        self._records.clear()
        self._indices.clear()
        self._n_full_stripped = 0
        self._trace_len = 0

    # -- trace -----------------------------------------------------------------------------
    def _append_trace(self, row: np.ndarray) -> None:
        if self._trace_len == self._trace.shape[0]:
            grown = np.empty((min(2 * self._trace.shape[0], self.max_trace_rows + 1),
                              len(TRACE_COLUMNS)))
            grown[: self._trace_len] = self._trace[: self._trace_len]
            self._trace = grown
        self._trace[self._trace_len] = row
        self._trace_len += 1
        if self._trace_len > self.max_trace_rows:
            half = self._trace_len // 2
            kept_old = self._trace[:half:2].copy()
            n_old = kept_old.shape[0]
            self._trace[n_old: n_old + self._trace_len - half] = self._trace[half: self._trace_len]
            self._trace[:n_old] = kept_old
            self._trace_len = n_old + self._trace_len - half

    @property
    def trace(self) -> np.ndarray:
        """Shape (n_rows, len(TRACE_COLUMNS)): a read-only view of the per-step trace."""
        view = self._trace[: self._trace_len]
        view.flags.writeable = False
        return view

    def trace_upto(self, index: int) -> np.ndarray:
        """Trace rows with step index <= `index` (for trails of a scrubbed step)."""
        trace = self.trace
        n = int(np.searchsorted(trace[:, 0], index, side="right"))
        return trace[:n]

    @staticmethod
    def column(name: str) -> int:
        """Column number of a TRACE_COLUMNS name."""
        try:
            return _COL[name]
        except KeyError:
            raise ValueError(f"column: unknown trace column {name!r}") from None
