"""Type stubs of the Rust extension ``tophammer._core`` (crates/tophammer-py). SI units."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: ``(name, unit, min, max, doc)`` of each command channel, in the order of a command array.
COMMAND_CHANNELS: List[Tuple[str, str, float, float, str]]
#: ``(name, unit, min, max, doc)`` of each sensor reading (the keys of ``Drill.step``'s dict).
MEASUREMENT_CHANNELS: List[Tuple[str, str, float, float, str]]
#: ``(name, unit)`` of each channel of a blow (the arrays under ``"blows"``).
BLOW_CHANNELS: List[Tuple[str, str]]

_Overrides = Union[None, Mapping[str, Any], Sequence[str]]
_Path = Union[str, PathLike[str]]
_Outcome = Tuple[str, Optional[str]]

class ScenarioError(ValueError):
    """Refused input: a scenario key, a command, an action, a state. The message is the
    command line's."""

    #: The dotted scenario key, command channel or quantity (None where there is none).
    key: Optional[str]
    #: The value given, as text.
    value: Optional[str]
    #: What is allowed, e.g. ``must be > 0``.
    allowed: Optional[str]
    #: Every problem as ``(key, value, allowed)`` (several when reported together).
    errors: List[Tuple[Optional[str], Optional[str], Optional[str]]]

class Scenario:
    """A scenario: TOML text, path (relative data files are read beside it) and overrides
    (``key=value``, the keys of ``--set``), validated with the command line's messages."""

    @staticmethod
    def load(path: _Path, overrides: _Overrides = None) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, path: _Path = "<text>.toml", overrides: _Overrides = None) -> Scenario: ...
    def with_overrides(self, overrides: _Overrides) -> Scenario: ...
    def set(self, key: str, value: Any) -> None:
        """Sets dotted ``key`` (SI units as the key names them); checked at once."""
    def get(self, key: str) -> Any:
        """The value of dotted ``key`` (``rock_profile.layers[0].to_m``), defaults included."""
    def __getitem__(self, key: str) -> Any: ...
    def __setitem__(self, key: str, value: Any) -> None: ...
    def validate(self) -> None:
        """Builds the drill as ``tophammer validate`` does (``ScenarioError`` if it cannot)."""
    def to_toml(self) -> str:
        """The complete scenario, every key, as TOML."""
    @property
    def text(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def overrides(self) -> List[str]: ...
    @property
    def name(self) -> str: ...

class DrillState:
    """The complete state of a drill (picklable; ``to_bytes`` is the library's format)."""

    @property
    def t(self) -> float:
        """Simulated time [s]."""
    def to_bytes(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> DrillState: ...

class Drill:
    """The coupled drill of a scenario, stepped from Python (the GIL released while it steps)."""

    def __init__(self, scenario: Scenario, seed: Optional[int] = None) -> None: ...
    def reset(self, seed: Optional[int] = None) -> Dict[str, Any]:
        """Back to t = 0, sensor noise streams from ``seed``; the readings (zero)."""
    def step(
        self,
        commands: Union[None, Mapping[str, float], Sequence[float], npt.NDArray[np.float64]],
        duration: float,
    ) -> Dict[str, Any]:
        """Holds ``commands`` [SI] for ``duration`` [s]; returns the sensors' readings (the
        ``MEASUREMENT_CHANNELS``) and under ``"blows"`` the blows analysed in the step, one
        array per ``BLOW_CHANNELS`` entry."""
    @property
    def t(self) -> float: ...
    @property
    def commands(self) -> Dict[str, float]: ...
    @property
    def exchange_period_s(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def last_step_rust_s(self) -> float: ...
    def totals(self) -> Dict[str, Any]: ...
    def summary(self) -> Dict[str, Any]: ...
    def get_state(self) -> DrillState: ...
    def set_state(self, state: DrillState) -> None: ...

def run(
    scenario: Scenario, out: Optional[str] = None, overwrite: bool = False
) -> Tuple[List[Tuple[str, float, List[Tuple[str, str, npt.NDArray[np.float64]]]]], Dict[str, Any]]: ...
def sweep_task(text: str, path: str, overrides: List[str], out: Optional[str] = None) -> _Outcome: ...
def sweep_local(
    text: str, path: str, runs: List[Tuple[List[str], Optional[str]]], jobs: int
) -> Tuple[List[_Outcome], bool]: ...
def sweep_combinations(axes: List[Tuple[str, List[str]]]) -> List[List[str]]: ...
def sweep_table(axes: List[Tuple[str, List[str]]], outcomes: List[_Outcome]) -> str: ...
def sweep_plot(
    out: str, axes: List[Tuple[str, List[str]]], outcomes: List[_Outcome], scenario: Scenario
) -> None: ...
def toml_text(value: Any) -> str: ...
