"""numba compilation in one place, and the pure-Python/numpy execution of the same kernels.

Every accelerated kernel in guamtune is written once, as a numba ``@njit`` function in a module.
``python_reference(module)`` rebuilds that module's kernels as plain Python functions that call each
other (not the compiled versions), so tests and benchmarks compare the compiled code against exactly
the same code interpreted by Python and numpy.
"""

from __future__ import annotations

import types
from typing import Any

import numba

#: The project's numba decorator: cached to disk, no fast-math (results must match NASA's bit for bit, nearly).
njit = numba.njit(cache=True, nogil=True)


def python_reference(module: types.ModuleType) -> types.SimpleNamespace:
    """Return the module's numba kernels as pure-Python functions sharing one namespace.

    Calls between kernels of the same module resolve to the pure versions, so no compiled code runs.
    """
    namespace: dict[str, Any] = dict(vars(module))
    pure: dict[str, Any] = {}
    for name, value in vars(module).items():
        if isinstance(value, numba.core.registry.CPUDispatcher):
            fn = value.py_func
            pure[name] = types.FunctionType(fn.__code__, namespace, name, fn.__defaults__, fn.__closure__)
    namespace.update(pure)
    return types.SimpleNamespace(**pure)

#: For small kernels called from hot loops: inlined into the caller at numba-IR level (no call overhead).
njit_inline = numba.njit(cache=True, nogil=True, inline="always")
