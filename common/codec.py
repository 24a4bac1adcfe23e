"""Blackboard values to JSON and back, losslessly: what recordings (and anything that ships values between
processes) use instead of pickle.

Encoded: None, bools, ints, strings, floats (NaN and infinities tagged), lists, tuples, dicts with string
keys, numpy arrays and scalars, and dataclasses of the project's own modules (``roverbt.*``: the only classes
decoding will construct, so a file cannot make the reader run anything else).
"""

from __future__ import annotations

import base64
import dataclasses
import importlib
import math
from typing import Any

import numpy as np

ALLOWED_PREFIX = "roverbt."


class CodecError(ValueError):
    """A value that cannot be encoded, or data that does not decode to an allowed value."""


def encode(value: Any) -> Any:
    """A JSON-ready form of ``value``.

    Raises:
        CodecError: a value of a type the codec does not know (say which).
    """
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else {"__float__": repr(value)}
    if isinstance(value, np.generic):
        return encode(value.item())
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        return {"__ndarray__": base64.b64encode(data.tobytes()).decode("ascii"), "dtype": data.dtype.str,
                "shape": list(data.shape)}
    if isinstance(value, tuple):
        return {"__tuple__": [encode(v) for v in value]}
    if isinstance(value, list):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            return {"__items__": [[encode(k), encode(v)] for k, v in value.items()]}
        return {k: encode(v) for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value)
        if not cls.__module__.startswith(ALLOWED_PREFIX):
            raise CodecError(f"cannot encode {cls.__module__}.{cls.__qualname__}: only roverbt's own dataclasses")
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: encode(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    raise CodecError(f"cannot encode a {type(value).__module__}.{type(value).__qualname__}")


def decode(data: Any) -> Any:
    """The value :func:`encode` made ``data`` from.

    Raises:
        CodecError: data naming a class outside roverbt, or malformed data.
    """
    if data is None or isinstance(data, bool | int | float | str):
        return data
    if isinstance(data, list):
        return [decode(v) for v in data]
    if not isinstance(data, dict):
        raise CodecError(f"cannot decode a {type(data).__name__}")
    if "__tuple__" in data:
        return tuple(decode(v) for v in data["__tuple__"])
    if "__float__" in data:
        return float(data["__float__"])
    if "__ndarray__" in data:
        try:
            raw = base64.b64decode(data["__ndarray__"])
            return np.frombuffer(raw, dtype=np.dtype(data["dtype"])).reshape(data["shape"]).copy()
        except (ValueError, TypeError, KeyError) as exc:
            raise CodecError(f"malformed array: {exc}") from None
    if "__items__" in data:
        return {decode(k): decode(v) for k, v in data["__items__"]}
    if "__dataclass__" in data:
        return _dataclass(data)
    return {k: decode(v) for k, v in data.items()}


def _dataclass(data: dict[str, Any]) -> Any:
    name = data["__dataclass__"]
    module, _, qualname = str(name).partition(":")
    if not module.startswith(ALLOWED_PREFIX) or not qualname:
        raise CodecError(f"refusing to build {name!r}: only roverbt's own dataclasses")
    try:
        cls: Any = importlib.import_module(module)
        for part in qualname.split("."):
            cls = getattr(cls, part)
    except (ImportError, AttributeError):
        raise CodecError(f"no class {name!r} in this version of roverbt") from None
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise CodecError(f"{name!r} is not a dataclass")
    values = {k: decode(v) for k, v in data.get("fields", {}).items()}
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(values) - set(fields)
    if unknown:
        raise CodecError(f"{name!r} has no field {', '.join(sorted(unknown))} in this version of roverbt")
    obj = cls(**{k: v for k, v in values.items() if fields[k].init})
    for k, v in values.items():
        if not fields[k].init:
            object.__setattr__(obj, k, v)
    return obj
