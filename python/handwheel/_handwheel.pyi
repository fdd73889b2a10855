# The stub of handwheel._handwheel, the native module (python/src/lib.rs). The public,
# documented API is handwheel/__init__.py; tests/test_stub.py checks this file against the
# built module with mypy's stubtest.
import os
from typing import Any, Dict, List, Optional, Tuple, Union, final

__all__ = ["SimulationError", "Simulation", "export_opensim", "params_json", "run", "sweep", "__version__"]

__version__: str

class SimulationError(RuntimeError):
    t_s: Optional[float]
    result: Any

_RunData = Tuple[str, List[str], bytes, int, Optional[str], Optional[float]]

def params_json() -> str: ...
def run(params: Dict[str, Any]) -> _RunData: ...
def export_opensim(dir: Union[str, os.PathLike[str]], params: Dict[str, Any]) -> _RunData: ...
def sweep(
    base: Dict[str, Any],
    vary: Optional[Dict[str, Any]] = None,
    runs: Optional[List[Dict[str, Any]]] = None,
    jobs: Optional[int] = None,
) -> str: ...

@final
class Simulation:
    def __new__(cls, params: Dict[str, Any]) -> Simulation: ...
    @property
    def columns(self) -> List[str]: ...
    @property
    def params_json(self) -> str: ...
    @property
    def time_s(self) -> float: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def done(self) -> bool: ...
    @property
    def state(self) -> Optional[Dict[str, Any]]: ...
    def step(self) -> Optional[List[float]]: ...
