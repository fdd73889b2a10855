"""handwheel from Python: the musculoskeletal driver model of Mehrabi, Sharif Razavian and
McPhee (2014), and its anatomical arm, as the command line runs them.

Every function takes the run parameters as keyword arguments, by the names that
``handwheel.params()`` lists (the same table as ``handwheel params`` and ``GET /api/params``),
in their units (degrees, N/mm, ms where the command line uses them)::

    >>> import handwheel
    >>> r = handwheel.run(grip_deg=60, criterion="torque")
    >>> r.summary["rms_lateral_error_m"]
    >>> r.timeseries["tau_elbow"]          # a numpy array, one value per 10 ms

- A bad parameter raises ``ValueError`` naming its option, its field and the allowed range,
  in the command line's words (``--grip-deg (grip_deg): 200 is outside the allowed range
  [0, 180] deg``). Nothing has run then.
- A numerical failure raises ``handwheel.SimulationError``; its ``result`` keeps the rows
  computed before it, and ``t_s`` says when it happened.
- The model runs without the GIL: Python threads run side by side.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _handwheel
from ._handwheel import SimulationError

__version__: str = _handwheel.__version__

__all__ = [
    "RunResult",
    "Simulation",
    "SimulationError",
    "export_opensim",
    "params",
    "run",
    "sweep",
]

#: A parameter's value: a number (numpy's scalars too), a choice's name, or a bool.
ParamValue = Union[float, int, str, bool, np.generic, None]


def params() -> Dict[str, List[Dict[str, Any]]]:
    """Every run parameter's name, option, unit, range, default and description.

    The same table as ``handwheel params`` and the server's ``GET /api/params``:
    ``{"numeric": [...], "choices": [...], "booleans": [...]}``.
    """
    table: Dict[str, List[Dict[str, Any]]] = json.loads(_handwheel.params_json())
    return table


class RunResult:
    """A run's outputs: what ``handwheel run`` writes as summary.json and timeseries.csv.

    Attributes:
        summary: summary.json as a dict (its ``params`` echo every parameter's value).
        timeseries: timeseries.csv as a dict of numpy arrays (float64, SI units, angles in
            rad), one value per 10 ms control interval, keyed by the CSV's column names in
            the CSV's order.
        failure: why the run stopped early, or None.
        failure_t_s: the simulated time of that failure (s), or None.
    """

    def __init__(
        self,
        summary: Dict[str, Any],
        timeseries: Dict[str, np.ndarray],
        failure: Optional[str],
        failure_t_s: Optional[float],
    ) -> None:
        self.summary = summary
        self.timeseries = timeseries
        self.failure = failure
        self.failure_t_s = failure_t_s

    @property
    def columns(self) -> List[str]:
        """The timeseries' column names, in timeseries.csv's order."""
        return list(self.timeseries)

    def __len__(self) -> int:
        """The number of control intervals recorded."""
        return len(self.timeseries["t"]) if "t" in self.timeseries else 0

    def to_pandas(self) -> Any:
        """The timeseries as a pandas DataFrame (pandas is an optional dependency)."""
        import pandas as pd  # type: ignore[import-untyped]  # optional: only this method needs it

        return pd.DataFrame(self.timeseries, columns=self.columns)

    def __repr__(self) -> str:
        state = f"failed: {self.failure}" if self.failure else "complete"
        return f"<handwheel.RunResult {len(self)} intervals, {state}>"


def _result(data: Any) -> RunResult:
    summary_text, columns, values, n_rows, failure, failure_t_s = data
    table = np.frombuffer(values, dtype="<f8").reshape(n_rows, len(columns))
    timeseries = {c: np.ascontiguousarray(table[:, i]) for i, c in enumerate(columns)}
    return RunResult(json.loads(summary_text), timeseries, failure, failure_t_s)


def _raise_if_failed(result: RunResult) -> RunResult:
    if result.failure is None:
        return result
    err = SimulationError(result.failure)
    err.t_s = result.failure_t_s
    err.result = result
    raise err


def run(**params: ParamValue) -> RunResult:
    """Run the closed loop once, as ``handwheel run`` does, and return its outputs.

    Args:
        **params: run parameters by name (``handwheel.params()``); the rest take their
            defaults. None also means the default.

    Raises:
        ValueError: a bad parameter (its option, field and range are named).
        SimulationError: a numerical failure; ``err.result`` holds the rows before it.
    """
    return _raise_if_failed(_result(_handwheel.run(params)))


def export_opensim(dir: Union[str, "os.PathLike[str]"], **params: ParamValue) -> RunResult:
    """Write the run as OpenSim 4 model and data files to ``dir``, as ``handwheel
    export-opensim`` does (the full model at every step), and return its outputs.

    Raises:
        ValueError: a bad parameter.
        SimulationError: a numerical failure (the files hold what was done before it).
        OSError: the files could not be written.
    """
    return _raise_if_failed(_result(_handwheel.export_opensim(dir, params)))


def sweep(
    vary: Optional[Mapping[str, Union[Iterable[ParamValue], str]]] = None,
    runs: Optional[Sequence[Mapping[str, ParamValue]]] = None,
    jobs: Optional[int] = None,
    as_frame: bool = False,
    **params: ParamValue,
) -> Any:
    """Many runs on every core, as ``handwheel sweep`` does: one row per run.

    Args:
        vary: a grid, parameter name -> its values (a list, or the command line's
            ``"START:STOP:COUNT"`` / ``"V1,V2"`` text); the runs are every combination, the
            last name varying fastest.
        runs: instead of ``vary``, one dict of parameters per run.
        jobs: worker threads (None: every core).
        as_frame: return a pandas DataFrame instead of a dict of arrays.
        **params: what every run shares; the swept values override them.

    Returns:
        sweep.csv's columns: ``index``, the swept parameters, the summary figures
        (``rms_lateral_error_m``, ``peak_tau_elbow_nm``, ...) and ``failure`` (None for a
        run that completed), as a dict of numpy arrays (or a DataFrame). A run that stopped
        early is a row with its failure, not an exception.

    Raises:
        ValueError: a bad parameter in any run (nothing has run then).
    """
    out = json.loads(
        _handwheel.sweep(
            dict(params),
            None if vary is None else dict(vary),
            None if runs is None else [dict(r) for r in runs],
            jobs,
        )
    )
    rows = out["rows"]
    table: Dict[str, np.ndarray] = {"index": np.array([r["index"] for r in rows], dtype=np.int64)}
    for c in out["columns"]:
        values = [r["values"].get(c) for r in rows]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        table[c] = np.array(values, dtype=np.float64 if numeric else object)
    for i, name in enumerate(out["figures"]):
        table[name] = np.array([r["figures"][i] for r in rows], dtype=np.float64)
    table["failure"] = np.array([r["failure"] for r in rows], dtype=object)
    if as_frame:
        import pandas as pd  # optional: only as_frame needs it

        return pd.DataFrame(table, columns=list(table))
    return table


class Simulation:
    """The closed loop, stepped from Python one 10 ms control interval at a time.

    >>> sim = handwheel.Simulation(grip_deg=60)
    >>> while (row := sim.step()) is not None:
    ...     print(row["t"], sim.state["theta_rad"])

    Stepping to the end gives the same rows as ``handwheel.run`` with the same parameters.
    """

    def __init__(self, **params: ParamValue) -> None:
        """Build the run (every solver and buffer, once).

        Raises:
            ValueError: a bad parameter.
            SimulationError: the run cannot start (e.g. an unreachable grip).
        """
        self._sim = _handwheel.Simulation(params)
        self._columns: List[str] = self._sim.columns
        self._rows: List[List[float]] = []

    @property
    def columns(self) -> List[str]:
        """The timeseries.csv columns each step's row holds."""
        return list(self._columns)

    @property
    def params(self) -> Dict[str, ParamValue]:
        """Every parameter's value, as summary.json echoes them."""
        values: Dict[str, ParamValue] = json.loads(self._sim.params_json)
        return values

    @property
    def time_s(self) -> float:
        """Simulated time (s)."""
        return self._sim.time_s

    @property
    def n_steps(self) -> int:
        """The number of control intervals of the run."""
        return self._sim.n_steps

    @property
    def done(self) -> bool:
        """Whether every interval has run."""
        return self._sim.done

    @property
    def state(self) -> Optional[Dict[str, Any]]:
        """The last interval's full record (SI units): time, car pose, wheel angle and rate,
        coordinates, joint torques, wrist force, muscle forces (and activations for the
        anatomical arm), steering torque. None before the first step."""
        return self._sim.state

    def step(self) -> Optional[Dict[str, float]]:
        """Advance one control interval and return its timeseries row by column name, or
        None when the run is done.

        Raises:
            SimulationError: a numerical failure, with ``t_s`` and ``result`` (the rows before
                it, also still in ``timeseries``).
        """
        try:
            row = self._sim.step()
        except SimulationError as err:
            # as handwheel.run's: the rows before the failure
            err.result = RunResult({}, self.timeseries, str(err), getattr(err, "t_s", None))
            raise
        if row is None:
            return None
        self._rows.append(row)
        return dict(zip(self._columns, row))

    @property
    def timeseries(self) -> Dict[str, np.ndarray]:
        """Every row stepped so far, as ``RunResult.timeseries`` (in time order, whichever
        threads stepped)."""
        rows = sorted(self._rows, key=lambda r: r[0])
        table = np.array(rows, dtype=np.float64).reshape(len(rows), len(self._columns))
        return {c: np.ascontiguousarray(table[:, i]) for i, c in enumerate(self._columns)}

