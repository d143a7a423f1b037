"""ocpstab: numerical stability of discretised optimal control problems, on CasADi."""

from __future__ import annotations

from .compare import Comparison as Comparison
from .compare import compare as compare
from .compare import solve_indirect_from_direct as solve_indirect_from_direct
from .direct import solve_direct as solve_direct
from .direct import transcribe_direct as transcribe_direct
from .errors import InputError as InputError
from .errors import ModelError as ModelError
from .errors import OcpstabError as OcpstabError
from .indirect import solve_indirect as solve_indirect
from .indirect import transcribe_indirect as transcribe_indirect
from .problem import Parameter as Parameter
from .problem import Problem as Problem
from .problem import quadratic_cost as quadratic_cost
from .result import Result as Result
from .result import Status as Status
from .scheme import EE as EE
from .scheme import IE as IE
from .scheme import MP as MP
from .scheme import Scheme as Scheme

__version__ = "0.1.0"

__all__ = [
    "EE",
    "IE",
    "MP",
    "Comparison",
    "InputError",
    "ModelError",
    "OcpstabError",
    "Parameter",
    "Problem",
    "Result",
    "Scheme",
    "Status",
    "compare",
    "quadratic_cost",
    "solve_direct",
    "solve_indirect",
    "solve_indirect_from_direct",
    "transcribe_direct",
    "transcribe_indirect",
]
