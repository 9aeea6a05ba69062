"""iemd: denoising of MEMS gyroscope signals by Interval Empirical Mode Decomposition.

The numerical work is done in Rust (``iemd_core``); this package converts
arrays and maps keyword options onto the Rust configuration.

Options are keyword arguments named after the fields of the configuration
sections (see :func:`default_config`), for example ``max_siftings=20`` sets
``{"emd": {"max_siftings": 20}}``. A whole section can be given as a dict
(``emd={"max_siftings": 20}``). An unknown keyword raises ``TypeError``.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _iemd

__version__: str = _iemd.__version__

__all__ = ["decompose", "decompose_axes", "default_config", "__version__"]

# Parameters of each sifting stop rule when only its name (or part of its
# parameters) is given, e.g. ``stop="cauchy"``. Rilling's are the library's
# defaults; S = 4 is libeemd's S-number; SD = 0.2 is the threshold of Huang et
# al. (1998) that PyEMD also uses; 10 fixed siftings as Huang et al. (2003).
_STOP_RULE_PARAMETERS: dict[str, dict[str, Any]] = {
    "rilling": {"theta1": 0.05, "theta2": 0.5, "alpha": 0.05},
    "cauchy": {"sd": 0.2},
    "s_number": {"s": 4},
    "fixed": {"siftings": 10},
}


def default_config() -> dict[str, Any]:
    """The default configuration, one dict per section.

    Returns a new dict each call (changing it changes nothing else). Its
    keys are the keyword options accepted by :func:`decompose`.

    Example::

        >>> iemd.default_config()["emd"]["max_siftings"]
        50
    """
    cfg: dict[str, Any] = json.loads(_iemd.default_config_json())
    return cfg


def _tagged(default: Any, value: Any) -> Any:
    """A tagged-union option (a dict with a ``"rule"`` tag): a name alone, or a
    dict missing some parameters, takes that rule's documented parameters."""
    if not (isinstance(default, dict) and "rule" in default):
        return value
    if isinstance(value, str):
        value = {"rule": value}
    if isinstance(value, dict) and isinstance(value.get("rule"), str):
        rule = value["rule"]
        if rule == default["rule"]:
            base = {k: v for k, v in default.items() if k != "rule"}
        else:
            base = dict(_STOP_RULE_PARAMETERS.get(rule, {}))
        return {"rule": rule, **base, **{k: v for k, v in value.items() if k != "rule"}}
    return value


def _plain(value: Any) -> Any:
    """numpy scalars and arrays to plain Python for JSON."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"option value {value!r} of type {type(value).__name__} is not supported")


def _config_json(options: dict[str, Any], func: str) -> str:
    """Maps keyword options onto the configuration and returns its JSON.

    A keyword is a section name (its value a dict of that section's fields)
    or a field name of exactly one section.
    """
    cfg = default_config()
    sections = {name: sec for name, sec in cfg.items() if isinstance(sec, dict)}
    owners: dict[str, list[str]] = {}
    for sname, sec in sections.items():
        for field in sec:
            owners.setdefault(field, []).append(sname)

    def put(sname: str, field: str, value: Any) -> None:
        sections[sname][field] = _tagged(sections[sname][field], value)

    for key, value in options.items():
        if key in sections:
            if not isinstance(value, dict):
                raise TypeError(f"{func}() option {key!r} takes a dict of its fields, got {type(value).__name__}")
            for field, v in value.items():
                if field not in sections[key]:
                    raise TypeError(f"{func}() got an unexpected keyword argument {key}[{field!r}]")
                put(key, field, v)
        elif key in owners:
            if len(owners[key]) > 1:
                where = ", ".join(f"{s}={{{key!r}: ...}}" for s in owners[key])
                raise TypeError(f"{func}() keyword {key!r} is ambiguous; give it as one of {where}")
            put(owners[key][0], key, value)
        else:
            raise TypeError(f"{func}() got an unexpected keyword argument {key!r}")
    return json.dumps(cfg, default=_plain)


def _as_float64(x: ArrayLike, name: str = "x") -> NDArray[np.float64]:
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold real numbers (float64 or float32), got dtype {a.dtype}")
    # Contiguous float64 for Rust; a copy only when the input is not already.
    return np.ascontiguousarray(a, dtype=np.float64)


def decompose(x: ArrayLike, **options: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Empirical mode decomposition of one series.

    x(t) = sum_i imfs[i](t) + residue(t), IMF 1 (``imfs[0]``) the highest
    frequency. Cubic-spline envelopes with 2 extrema mirrored at each end;
    sifting stops by Rilling's criterion (theta1 0.05, theta2 0.5, alpha
    0.05) by default, at most 50 siftings per IMF.

    Parameters
    ----------
    x : array_like, 1-D
        The samples (any unit, e.g. deg/s), float64 or float32 (converted to
        float64), any strides. NaN or inf raise ``ValueError``.
    **options
        Fields of the configuration (see :func:`default_config`), e.g.
        ``max_siftings=50`` (cap per IMF), ``max_imfs=None`` (no limit),
        ``mirror_extrema=2``, ``stop="rilling"`` / ``"cauchy"`` (SD 0.2) /
        ``"s_number"`` (S 4) / ``"fixed"`` (10 siftings), or a dict such as
        ``stop={"rule": "s_number", "s": 3}``.

    Returns
    -------
    imfs : ndarray, shape (n_imfs, N), float64
        The IMFs, fastest first; n_imfs is 0 when x has fewer than three
        extrema (a constant, a ramp, fewer than 4 samples).
    residue : ndarray, shape (N,), float64
        What is left; ``imfs.sum(0) + residue`` equals x to rounding.

    Raises
    ------
    ValueError
        Empty input, NaN or inf, an option out of range, x not 1-D.
    TypeError
        Unknown keyword, an option of the wrong type, non-numeric x.

    Example
    -------
    >>> import numpy as np, iemd
    >>> t = np.arange(6000) / 100.0                     # 60 s at 100 Hz
    >>> x = np.sin(2 * np.pi * 5 * t) + 0.5 * np.sin(2 * np.pi * 0.5 * t)
    >>> imfs, residue = iemd.decompose(x, max_siftings=20)
    >>> bool(np.allclose(imfs.sum(axis=0) + residue, x))
    True
    """
    a = _as_float64(x)
    if a.ndim != 1:
        raise ValueError(f"x must be 1-D, got shape {a.shape}; use decompose_axes for several axes")
    return _iemd.decompose(a, _config_json(options, "decompose"))


def decompose_axes(
    x: ArrayLike, axis: int = 0, **options: Any
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Empirical mode decomposition of each axis of a 2-D array, in parallel.

    Parameters
    ----------
    x : array_like, 2-D
        Several axes of one recording, float64 or float32, any strides.
    axis : int, default 0
        The time axis: 0 when samples are rows and axes columns (shape
        (N, n_axes), as a CSV reads), 1 for shape (n_axes, N).
    **options
        As for :func:`decompose`.

    Returns
    -------
    list of (imfs, residue)
        One pair per axis, each as :func:`decompose` returns it (the axes may
        have different numbers of IMFs). The result for an axis is identical
        to calling :func:`decompose` on it.

    Example
    -------
    >>> x = np.random.default_rng(0).standard_normal((36000, 3))
    >>> [imfs.shape[1] for imfs, _ in iemd.decompose_axes(x)]
    [36000, 36000, 36000]
    """
    a = _as_float64(x)
    if a.ndim != 2:
        raise ValueError(f"x must be 2-D, got shape {a.shape}")
    if axis not in (0, 1, -1, -2):
        raise ValueError(f"axis must be 0 or 1 for a 2-D array, got {axis}")
    rows = np.ascontiguousarray(np.moveaxis(a, axis, -1))
    return _iemd.decompose_axes(rows, _config_json(options, "decompose_axes"))
