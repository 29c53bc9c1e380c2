"""tophammer: a simulator of hydraulic top-hammer rock drills, from Python.

The core is the Rust library (hydraulic feed and rotation circuits, a finite-element drill
string reduced to modes and stepped exactly, percussion, rock); this package drives it:

- ``load(name_or_path, overrides)``: a scenario (bundled by name, e.g. ``"paper"``, or a TOML
  file), with overrides of the same keys as the command line's ``--set``;
- ``run(scenario, out=None)``: the coupled run of ``tophammer run``; groups as NumPy arrays with
  names and units, the summary as a dict, the results folder of the CLI when ``out`` is given;
- ``Drill(scenario)``: step by step, ``reset(seed)``, ``step(commands, duration)``,
  ``get_state()`` / ``set_state()`` (states pickle);
- ``sweep(scenario, vary, client=None)``: one run per combination, in process or on a Dask
  cluster, with the table ``tophammer sweep`` writes;
- ``tophammer.gym``: the Gymnasium environment ``tophammer/Drill-v0``.

Units are SI everywhere (m, s, kg, N, Pa, rad, m^3/s); each channel carries its unit.
Every refused input raises ``ScenarioError`` (a ``ValueError``) with ``key``, ``value`` and
``allowed``. See docs/python.md.
"""

from __future__ import annotations

import os
import pathlib
import uuid
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import (
    BLOW_CHANNELS,
    COMMAND_CHANNELS,
    MEASUREMENT_CHANNELS,
    Drill,
    DrillState,
    Scenario,
    ScenarioError,
    __version__,
)

__all__ = [
    "BLOW_CHANNELS",
    "COMMAND_CHANNELS",
    "MEASUREMENT_CHANNELS",
    "Drill",
    "DrillState",
    "Group",
    "Results",
    "Scenario",
    "ScenarioError",
    "SweepTable",
    "bundled_scenarios",
    "load",
    "run",
    "sweep",
]

#: The scenarios shipped with the package (the repository's ``scenarios/``).
SCENARIOS_DIR = pathlib.Path(__file__).resolve().parent / "scenarios"

Overrides = Union[None, Mapping[str, Any], Sequence[str]]
PathLike = Union[str, "os.PathLike[str]"]


def _refused(key: str, value: Any, allowed: str) -> ScenarioError:
    """``ScenarioError`` for one refused value, with its ``key``, ``value`` and ``allowed``."""
    err = ScenarioError(f"`{key}` = {value}: {allowed}")
    err.key, err.value, err.allowed = key, str(value), allowed
    err.errors = [(err.key, err.value, err.allowed)]
    return err


def bundled_scenarios() -> List[str]:
    """The names of the bundled scenarios (``"paper"``, ``"layered"``, ...)."""
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml"))


def load(scenario: Union[str, PathLike, Scenario], overrides: Overrides = None) -> Scenario:
    """A scenario: a bundled one by name (``"paper"``), a TOML file, or a ``Scenario`` (then
    ``overrides`` are added to its own). ``overrides`` is a dict ``{key: value}`` or a list of
    ``"key=value"`` (the keys of ``--set``, SI units as the key names them)."""
    if isinstance(scenario, Scenario):
        return scenario.with_overrides(overrides or {})
    path = pathlib.Path(scenario)
    if path.suffix == "" and not path.exists():
        bundled = SCENARIOS_DIR / f"{path.name}.toml"
        if not bundled.exists():
            allowed = f"no such file nor bundled scenario; bundled: {', '.join(bundled_scenarios())}"
            raise _refused("scenario", path, allowed)
        path = bundled
    return Scenario.load(str(path), overrides)


class Group:
    """One recorded group: its time ``t`` [s], its channels (NumPy arrays) and their units."""

    def __init__(self, name: str, period_s: float, columns: Iterable[tuple]):
        self.name = name
        #: Sampling period [s].
        self.period_s = period_s
        self.units: Dict[str, str] = {}
        self.data: Dict[str, np.ndarray] = {}
        for channel, unit, values in columns:
            self.units[channel] = unit
            self.data[channel] = values

    @property
    def t(self) -> np.ndarray:
        """Time of each row [s]."""
        return self.data["t"]

    @property
    def names(self) -> List[str]:
        """The channel names, ``t`` first (the CSV's column order)."""
        return list(self.data)

    def __getitem__(self, channel: str) -> np.ndarray:
        return self.data[channel]

    def __contains__(self, channel: str) -> bool:
        return channel in self.data

    def __repr__(self) -> str:
        return f"Group({self.name!r}, {len(self.t)} rows, {len(self.data) - 1} channels)"


class Results:
    """What ``run`` returns: ``groups`` by name (``strain``, ``drill``, ``blows``), the
    ``summary`` (the figures of ``summary.json``) and the results folder ``out`` (or None)."""

    def __init__(self, groups: Dict[str, Group], summary: Dict[str, Any], out: Optional[str]):
        self.groups = groups
        self.summary = summary
        self.out = out

    def __getitem__(self, group: str) -> Group:
        return self.groups[group]

    def __repr__(self) -> str:
        return f"Results(groups={list(self.groups)}, out={self.out!r})"


def run(
    scenario: Union[str, PathLike, Scenario],
    out: Optional[PathLike] = None,
    overwrite: bool = False,
) -> Results:
    """The coupled run of ``scenario`` (``tophammer run``), the GIL released while it runs.

    With ``out``, the results folder of the command line is written there (CSV, NPZ, MAT,
    ``summary.json``, plots, ``status.json``: the same files, bit for bit); ``overwrite``
    replaces an earlier results folder. Ctrl-C ends the run between exchange intervals, marks
    the folder ``partial`` and raises ``KeyboardInterrupt``."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    folder = None if out is None else os.fspath(out)
    groups, summary = _core.run(sc, folder, overwrite)
    return Results({g[0]: Group(*g) for g in groups}, summary, folder)


class SweepTable:
    """The table of a sweep: ``csv`` is the text of ``sweep.csv`` as ``tophammer sweep``
    writes it; ``header`` its columns (``name [unit]``), ``names`` and ``units`` the same
    split, and ``rows`` (one dict per run keyed by the names, values parsed: numbers,
    booleans, text) the same data."""

    def __init__(self, csv_text: str):
        import csv
        import io

        self.csv = csv_text
        reader = csv.reader(io.StringIO(csv_text))
        self.header: List[str] = next(reader)
        split = [h[:-1].split(" [", 1) if h.endswith("]") else [h, ""] for h in self.header]
        self.names: List[str] = [n for n, _ in split]
        self.units: Dict[str, str] = {n: u for n, u in split}
        self.rows: List[Dict[str, Any]] = [
            {k: _parse_cell(v) for k, v in zip(self.names, row)} for row in reader
        ]

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` as a float array (NaN where a run has no value)."""
        return np.array(
            [r[name] if isinstance(r[name], (int, float)) else np.nan for r in self.rows],
            dtype=float,
        )

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        return f"SweepTable({len(self.rows)} runs, {len(self.header)} columns)"


def _parse_cell(v: str) -> Any:
    if v in ("true", "false"):
        return v == "true"
    try:
        return int(v)
    except ValueError:
        pass
    try:
        return float(v)
    except ValueError:
        return v


def _axes(vary: Mapping[str, Iterable[Any]]) -> List[tuple]:
    if not isinstance(vary, Mapping) or not vary:
        raise _refused("vary", vary, "must be a non-empty dict {key: [values]}")
    axes = []
    for key, values in vary.items():
        texts = [_core.toml_text(v) for v in values]
        if not texts:
            raise _refused(key, "[]", "a varied key needs at least one value")
        axes.append((key, texts))
    return axes


def _sweep_task(text: str, path: str, overrides: List[str], out: Optional[str]) -> tuple:
    """One run of a sweep on a Dask worker (in Rust, the GIL released)."""
    return _core.sweep_task(text, path, overrides, out)


def sweep(
    scenario: Union[str, PathLike, Scenario],
    vary: Mapping[str, Iterable[Any]],
    client: Any = None,
    out: Optional[PathLike] = None,
    jobs: Optional[int] = None,
) -> SweepTable:
    """One coupled run of ``scenario`` per combination of the ``vary`` values (a dict
    ``{key: [values]}``, the keys of ``--vary``; first key slowest, as ``tophammer sweep``).

    In process by default (``jobs`` runs at a time, default the cores); on a Dask cluster when
    ``client`` (a ``dask.distributed.Client``) is given: each task sends the scenario as TOML
    text plus its overrides and runs it in Rust on a worker. With ``out``, each run writes
    ``out/run_NNNN`` (no plots), the table ``out/sweep.csv`` and its plot ``out/sweep.png``
    (``sweep_<key>.png`` per key when several are varied). The table is the same for any
    number of workers. Every combination is checked before any run (``ScenarioError``)."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    axes = _axes(vary)
    combos = _core.sweep_combinations(axes)
    runs = []
    for i, values in enumerate(combos):
        overrides = list(sc.overrides) + [f"{k}={v}" for (k, _), v in zip(axes, values)]
        Scenario.from_toml(sc.text, str(sc.path), overrides)  # refuses a bad value at once
        folder = None if out is None else os.path.join(os.fspath(out), f"run_{i + 1:04d}")
        runs.append((overrides, folder))
    if out is not None:
        os.makedirs(out, exist_ok=True)
    interrupted = False
    if client is None:
        n = jobs if jobs is not None else (os.cpu_count() or 1)
        outcomes, interrupted = _core.sweep_local(sc.text, str(sc.path), runs, n)
    else:
        outcomes = _dask_outcomes(client, sc, runs)
    table = SweepTable(_core.sweep_table(axes, outcomes))
    if out is not None:
        with open(os.path.join(os.fspath(out), "sweep.csv"), "w", newline="") as f:
            f.write(table.csv)
        _core.sweep_plot(os.fspath(out), axes, outcomes, sc)
    if interrupted:
        raise KeyboardInterrupt
    return table


def _dask_outcomes(client: Any, sc: Scenario, runs: List[tuple]) -> List[tuple]:
    tag = uuid.uuid4().hex
    futures = [
        client.submit(_sweep_task, sc.text, str(sc.path), o, f, key=f"tophammer-{tag}-{i}", pure=False)
        for i, (o, f) in enumerate(runs)
    ]
    try:
        return [tuple(r) for r in client.gather(futures)]
    except KeyboardInterrupt:
        client.cancel(futures)
        raise

