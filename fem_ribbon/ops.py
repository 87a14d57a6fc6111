"""Two arithmetic back-ends, UFL and numpy, so each formula is written once and used by both."""
import types

import numpy as np
import ufl

__all__ = ["UFL", "NUMPY"]

UFL = types.SimpleNamespace(
    log=ufl.ln, sqrt=ufl.sqrt, abs=abs, tanh=ufl.tanh,
    where=lambda cond, a, b: ufl.conditional(cond, a, b),
    lt=ufl.lt, max=lambda a, b: ufl.max_value(a, b),
    min=lambda a, b: ufl.min_value(a, b), atan=ufl.atan, sin=ufl.sin,
)
NUMPY = types.SimpleNamespace(
    log=np.log, sqrt=np.sqrt, abs=np.abs, tanh=np.tanh, where=np.where, lt=np.less, max=np.maximum,
    min=np.minimum, atan=np.arctan, sin=np.sin,
)
