"""The proof engine: claims → strategies → verdicts with evidence.

>>> import sympy as sp
>>> from shapeverify.engine import Identity, verify
>>> x = sp.Symbol("x", real=True)
>>> verify(Identity(id="demo", title="sin² + cos² = 1", provenance="-",
...                 expr=sp.sin(x)**2 + sp.cos(x)**2 - 1)).verdict.value
'PROVED'
"""

from . import computed, critical, dynamic, equilibrium, packing, statistical  # noqa: F401  (they register their claim kinds)
from .claims import PSD, Claim, Identity, Limit, Sign, ZeroSet, along_flow, time_derivative
from .domain import Domain, FunctionSpec
from .runner import verify, verify_all
from .verdict import Result, Verdict

__all__ = [
    "PSD",
    "Claim",
    "Domain",
    "FunctionSpec",
    "Identity",
    "Limit",
    "Result",
    "Sign",
    "Verdict",
    "ZeroSet",
    "along_flow",
    "time_derivative",
    "verify",
    "verify_all",
]
