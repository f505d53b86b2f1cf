"""Export of one episode: per-step data as CSV (and Parquet with the ``parquet`` extra) and its
metrics as JSON.

The per-step table has one row per instant t_k, k = 0 … n (n control steps): the state at t_k
and, for k < n, the command chosen at t_k and held over [t_k, t_{k+1}] with what the planner
requested, its status, the wall-clock compute time and the swept clearance of that step. The
last row (k = n) is the final state; its step columns are empty (NaN, status ``""``).
:func:`episode_columns` returns the same table as a dict of numpy columns, which
``pandas.DataFrame`` accepts as it is.

Examples
--------
>>> from edwa_opt import get_fixture, make_planner, simulate
>>> from edwa_opt.export import episode_columns
>>> log = simulate(make_planner("goal-seeking"), get_fixture("classic").replace(max_steps=5))
>>> columns = episode_columns(log)
>>> list(columns)[:4], columns["time"].size == log.n_steps + 1
(['step', 'time', 'x', 'y'], True)
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

import numpy as np

from .errors import OptionalDependencyError
from .metrics import METRICS, episode_metrics

if TYPE_CHECKING:  # pragma: no cover
    from .simulator import EpisodeLog

__all__ = ["STEP_COLUMNS", "episode_columns", "write_steps_csv", "write_steps_parquet",
           "write_metrics_json", "export_episode"]

#: Every column of the per-step table, with its meaning and unit, in the order written.
STEP_COLUMNS: Mapping[str, str] = {
    "step": "control step k (int)",
    "time": "t_k = k·dt, s",
    "x": "robot x at t_k, m",
    "y": "robot y at t_k, m",
    "theta": "robot heading at t_k, rad",
    "v": "linear velocity at t_k (applied over the step that ended at t_k), m/s",
    "omega": "angular velocity at t_k, rad/s",
    "v_cmd": "applied linear velocity command over [t_k, t_k+1] (after saturation), m/s",
    "omega_cmd": "applied angular velocity command over [t_k, t_k+1], rad/s",
    "v_req": "linear velocity the planner requested, m/s",
    "omega_req": "angular velocity the planner requested, rad/s",
    "saturated": "the request left V_c ∩ V_d and was saturated (bool)",
    "status": "planner status of the step (str)",
    "compute_time": "wall-clock seconds of the plan call",
    "objective": "objective of the chosen plan",
    "clearance": "smallest swept robot-to-obstacle gap over the step, m",
}


def episode_columns(log: "EpisodeLog") -> dict[str, np.ndarray]:
    """The per-step table of ``log`` as columns (see :data:`STEP_COLUMNS`), n + 1 rows each."""
    n = log.n_steps

    def per_step(values, fill=math.nan, dtype=float):
        out = np.full(n + 1, fill, dtype=dtype)
        out[:n] = values
        return out

    states = np.asarray(log.states, dtype=float)
    return {
        "step": np.arange(n + 1),
        "time": np.asarray(log.times, dtype=float),
        "x": states[:, 0], "y": states[:, 1], "theta": states[:, 2],
        "v": states[:, 3], "omega": states[:, 4],
        "v_cmd": per_step(log.commands[:, 0]), "omega_cmd": per_step(log.commands[:, 1]),
        "v_req": per_step(log.requested[:, 0]), "omega_req": per_step(log.requested[:, 1]),
        "saturated": per_step(log.violations, False, bool),
        "status": per_step(np.asarray(log.statuses, dtype=object), "", object),
        "compute_time": per_step(log.compute_times),
        "objective": per_step(log.objectives),
        "clearance": per_step(log.clearance),
    }


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return "" if math.isnan(value) else repr(float(value))  # repr: exact round trip
    return str(value)


def write_steps_csv(log: "EpisodeLog", path) -> Path:
    """The per-step table as CSV (empty cells where a value does not exist)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = episode_columns(log)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(zip(*([_cell(v) for v in col] for col in columns.values())))
    return path


def write_steps_parquet(log: "EpisodeLog", path) -> Path:
    """The per-step table as Parquet (typed columns).

    Raises
    ------
    OptionalDependencyError
        Without pyarrow (``pip install 'edwa-opt[parquet]'``).
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise OptionalDependencyError("Parquet export needs pyarrow: pip install "
                                      "'edwa-opt[parquet]' (or pip install pyarrow)") from None
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = episode_columns(log)
    columns["status"] = columns["status"].astype(str)
    pq.write_table(pa.table(columns), path)
    return path


def _json_value(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def _json_default(value):
    if isinstance(value, np.generic):  # numpy scalars from metrics computed elsewhere
        return _json_value(value.item())
    raise TypeError(f"metric value {value!r} of type {type(value).__name__} is not JSON")


def write_metrics_json(metrics: Mapping, path, *, message: str = "",
                       units: Mapping[str, str] | None = None) -> Path:
    """Metrics (a row of :func:`~edwa_opt.metrics.episode_metrics`) as JSON: ``{"metrics":
    {...}, "units": {...}, "message": ...}``; NaN becomes null and ±inf the strings
    ``"inf"``/``"-inf"`` (JSON has neither). ``units`` describes the keys
    (:data:`~edwa_opt.metrics.METRICS` by default)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    units = METRICS if units is None else units
    doc = {"metrics": {k: _json_value(v) for k, v in metrics.items()},
           "units": {k: units[k] for k in metrics if k in units},
           "message": message}
    path.write_text(json.dumps(doc, indent=2, ensure_ascii=False, default=_json_default) + "\n")
    return path


def export_episode(log: "EpisodeLog", directory, *, stem: str = "",
                   parquet: bool | None = None, metrics: Mapping | None = None,
                   units: Mapping[str, str] | None = None) -> dict[str, Path]:
    """Write an episode's per-step data and metrics into ``directory``.

    Files: ``steps.csv``, ``steps.parquet`` (see ``parquet``) and ``metrics.json``, each
    prefixed by ``{stem}_`` when ``stem`` is given (several runs in one folder). A caller that
    records its configuration (``config.json``) writes it into the same folder.

    Parameters
    ----------
    log : EpisodeLog
    directory : str or Path
        Created when missing.
    stem : str
        Prefix of the file names (none by default).
    parquet : bool, optional
        True: write Parquet (an error without pyarrow); False: never; None (default): when
        pyarrow is installed.
    metrics : mapping, optional
        The metrics to write; :func:`~edwa_opt.metrics.episode_metrics` of ``log`` by default.
    units : mapping, optional
        Meaning and unit of each metric key (:data:`~edwa_opt.metrics.METRICS` by default).

    Returns
    -------
    dict
        ``{"steps_csv": path, "steps_parquet": path (when written), "metrics": path}``.
    """
    directory = Path(directory)
    prefix = f"{stem}_" if stem else ""
    files = {"steps_csv": write_steps_csv(log, directory / f"{prefix}steps.csv")}
    if parquet is None:
        try:
            import pyarrow  # noqa: F401
            parquet = True
        except ImportError:
            parquet = False
    if parquet:
        files["steps_parquet"] = write_steps_parquet(log, directory / f"{prefix}steps.parquet")
    files["metrics"] = write_metrics_json(episode_metrics(log) if metrics is None else metrics,
                                          directory / f"{prefix}metrics.json",
                                          message=log.message, units=units)
    return files
