"""ocpstab: numerical stability of discretised optimal control problems, on CasADi."""

from __future__ import annotations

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
    "InputError",
    "ModelError",
    "OcpstabError",
    "Parameter",
    "Problem",
    "Result",
    "Scheme",
    "Status",
    "quadratic_cost",
    "solve_indirect",
    "transcribe_indirect",
]
