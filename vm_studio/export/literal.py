"""Pretty, exact Python source for a parameter literal (the ``PARAMETERS = ...`` of an exported block).

``BlockParameters.to_literal()`` returns plain Python values (dicts, lists, tuples, str, int, float, bool,
None; numpy scalars and arrays are accepted and written as Python numbers and lists). Floats are written
with ``repr``, which round-trips every float64 exactly, so the exported block computes with the very same
numbers as the app. Non-finite floats are written as ``float('inf')`` / ``float('nan')``.
:func:`evaluate_literal` reads such text back (no names other than ``float`` are available).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["evaluate_literal", "format_literal", "plain"]

_INDENT = "    "
_WIDTH = 100


def plain(value: Any) -> Any:
    """``value`` with numpy scalars/arrays turned into Python numbers/lists (recursively)."""
    try:
        import numpy as np
    except ImportError:  # pragma: no cover - numpy is a dependency
        np = None  # type: ignore[assignment]  # numpy is optional here
    if np is not None:
        if isinstance(value, np.ndarray):
            return [plain(v) for v in value.tolist()] if value.ndim else plain(value.item())
        if isinstance(value, np.generic):
            return plain(value.item())
    if isinstance(value, dict):
        return {plain(k): plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [plain(v) for v in value]
    if isinstance(value, tuple):
        return tuple(plain(v) for v in value)
    return value


def _scalar(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "float('nan')"
        if math.isinf(value):
            return "float('inf')" if value > 0 else "-float('inf')"
        return repr(value)
    if isinstance(value, int | str):
        return repr(value)
    raise TypeError(f"cannot write a {type(value).__name__} as a parameter literal: {value!r}")


def _format(value: Any, level: int) -> str:
    if isinstance(value, dict | list | tuple):
        one_line = _one_line(value)
        if one_line is not None and len(one_line) + len(_INDENT) * level <= _WIDTH:
            return one_line
        inner = _INDENT * (level + 1)
        if isinstance(value, dict):
            items = [f"{inner}{_scalar(k)}: {_format(v, level + 1)}," for k, v in value.items()]
            return "{\n" + "\n".join(items) + "\n" + _INDENT * level + "}"
        open_, close = ("[", "]") if isinstance(value, list) else ("(", ")")
        if all(not isinstance(v, dict | list | tuple) for v in value):
            # A long vector of numbers: fill lines instead of one number per line.
            lines: list[str] = []
            line = inner
            for v in value:
                text = _scalar(v) + ","
                if len(line) + len(text) + 1 > _WIDTH and line.strip():
                    lines.append(line.rstrip())
                    line = inner
                line += text + " "
            lines.append(line.rstrip())
            return open_ + "\n" + "\n".join(lines) + "\n" + _INDENT * level + close
        items = [f"{inner}{_format(v, level + 1)}," for v in value]
        return open_ + "\n" + "\n".join(items) + "\n" + _INDENT * level + close
    return _scalar(value)


def _one_line(value: Any) -> str | None:
    if isinstance(value, dict):
        parts = []
        for k, v in value.items():
            text = _one_line(v) if isinstance(v, dict | list | tuple) else _scalar(v)
            if text is None:
                return None
            parts.append(f"{_scalar(k)}: {text}")
        return "{" + ", ".join(parts) + "}"
    if isinstance(value, list | tuple):
        parts = []
        for v in value:
            text = _one_line(v) if isinstance(v, dict | list | tuple) else _scalar(v)
            if text is None:
                return None
            parts.append(text)
        if isinstance(value, tuple):
            return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"
        return "[" + ", ".join(parts) + "]"
    return _scalar(value)


def format_literal(value: Any) -> str:
    """Python source text for ``value`` (see module docstring); ``evaluate_literal`` inverts it."""
    return _format(plain(value), 0)


def evaluate_literal(text: str) -> Any:
    """Evaluate text written by :func:`format_literal` (only literals and ``float(...)`` are allowed)."""
    import ast

    tree = ast.parse(text, mode="eval")
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            ok = (
                isinstance(node.func, ast.Name)
                and node.func.id == "float"
                and len(node.args) == 1
                and isinstance(node.args[0], ast.Constant)
                and node.args[0].value in ("inf", "nan")
            )
            if not ok:
                raise ValueError("parameter literal may only call float('inf') or float('nan')")
        elif isinstance(node, ast.Name) and node.id != "float":
            raise ValueError(f"parameter literal refers to the name {node.id!r}")
    return eval(compile(tree, "<parameters>", "eval"), {"__builtins__": {"float": float}}, {})
