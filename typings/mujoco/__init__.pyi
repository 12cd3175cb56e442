# MuJoCo ships compiled bindings without type stubs: every attribute type-checks as Any (the bindings' own
# docstrings are the reference). This partial stub only tells pyright that the module exists.
from typing import Any

from . import batch as batch

def __getattr__(name: str) -> Any: ...
