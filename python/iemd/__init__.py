"""iemd: denoising of MEMS gyroscope signals by Interval Empirical Mode Decomposition.

The numerical work is done in Rust (``iemd_core``); this package converts
arrays and maps keyword options onto the Rust configuration.

Options are keyword arguments named after the fields of the configuration
sections (see :func:`default_config`), for example ``max_siftings=20`` sets
``{"emd": {"max_siftings": 20}}``. A whole section can be given as a dict
(``emd={"max_siftings": 20}``). An unknown keyword raises ``TypeError``
naming it.

Arrays: 1-D, or 2-D with ``axis=`` naming the time axis; anything
``numpy.asarray`` turns into real numbers (lists, pandas Series and
DataFrames). Series-shaped results (denoised series, IMFs, residues) come
back in the input's dtype when it is float32 or float64 (float64 otherwise);
the work is done in float64. Any strides are read correctly; float64 data
whose series are contiguous in memory (1-D, or each time series of a 2-D
array, as in a C-ordered (n_axes, N) or a Fortran-ordered (N, n_axes) array
or a DataFrame) are read without a copy. The GIL is released while Rust
works, so Python threads calling the package run in parallel. Bad values
(NaN, inf, too short an input, an option out of range) raise ``ValueError``;
wrong types ``TypeError``.

:class:`Stream` denoises sample by sample, with a fixed lag, for a loop
that cannot wait for the whole record.
"""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _iemd

__version__: str = _iemd.__version__

__all__ = [
    "IemdResult",
    "Stream",
    "allan",
    "ar_fit",
    "decompose",
    "denoise",
    "iemd",
    "decompose_axes",
    "default_config",
    "noise_coefficients",
    "simulate",
    "__version__",
]

# Parameters of each sifting stop rule when only its name (or part of its
# parameters) is given, e.g. ``stop="cauchy"``. Cauchy's SD 0.2 is the library's
# default; Rilling's are those of Rilling et al. (2003); S = 4 is libeemd's S-number; SD = 0.2 is the threshold of Huang et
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


def _config_json(options: dict[str, Any], func: str, only: tuple[str, ...] | None = None) -> str:
    """Maps keyword options onto the configuration and returns its JSON.

    A keyword is a section name (its value a dict of that section's fields)
    or a field name of exactly one section; ``only`` names the sections that
    ``func`` uses (the others' keywords are unexpected there).
    """
    cfg = default_config()
    sections = {name: sec for name, sec in cfg.items()
                if isinstance(sec, dict) and (only is None or name in only)}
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


def _samples(x: ArrayLike, name: str = "x") -> tuple[NDArray[np.float64], np.dtype[Any]]:
    """x as float64 (its strides kept: the extension reads any strides, so
    float64 input is never copied here), and the dtype of series-shaped
    results: float32 for float32 input, float64 otherwise."""
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold real numbers (float64 or float32), got dtype {a.dtype}")
    out = np.dtype(np.float32) if a.dtype.kind == "f" and a.dtype.itemsize == 4 else np.dtype(np.float64)
    return a.astype(np.float64, copy=False), out


def _as_float64(x: ArrayLike, name: str = "x") -> NDArray[np.float64]:
    return _samples(x, name)[0]


def _real(value: Any, name: str, func: str) -> float:
    """A real-number argument (Python or numpy scalar), else TypeError; one too
    large for a float, ValueError. Its range is checked in Rust."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{func}() {name} must be a real number, got {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{func}() {name} = {value} is too large for a float") from None


def _int(value: Any, name: str, func: str, low: int | None = None, high: int | None = None) -> int:
    """An integer argument (Python or numpy), else TypeError; outside
    [low, high], ValueError (rather than OverflowError on the way to Rust)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{func}() {name} must be an int, got {type(value).__name__}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        lo = "" if low is None else f"{low}"
        hi = "" if high is None else f"{high}"
        raise ValueError(f"{func}() {name} must lie in {lo}..={hi}, got {v}")
    return v


def _str(value: Any, name: str, func: str) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{func}() {name} must be a string, got {type(value).__name__}")
    return value


def _time_rows(a: NDArray[np.float64], axis: Any, func: str) -> NDArray[np.float64]:
    """A (n_axes, N) view of a 2-D array whose time axis is ``axis`` (no copy)."""
    ax = _int(axis, "axis", func)
    if ax not in (0, 1, -1, -2):
        raise ValueError(f"{func}() axis must be 0 or 1 for a 2-D array, got {ax}")
    return np.moveaxis(a, ax, -1)


def _pack_columns(series: list[NDArray[np.float64]], like: NDArray[Any], axis: int,
                  dtype: np.dtype[Any]) -> NDArray[Any]:
    """Series of length N stacked into an array of the 2-D input's shape (time
    along ``axis``), in its memory order (C or Fortran) and in ``dtype``."""
    order: Literal["C", "F"] = "F" if like.flags.f_contiguous and not like.flags.c_contiguous else "C"
    out = np.empty(like.shape, dtype=dtype, order=order)
    rows = np.moveaxis(out, axis, -1)
    for k, y in enumerate(series):
        rows[k] = y
    return out


def decompose(x: ArrayLike, **options: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Empirical mode decomposition of one series.

    x(t) = sum_i imfs[i](t) + residue(t), IMF 1 (``imfs[0]``) the highest
    frequency. Cubic-spline envelopes with 2 extrema mirrored at each end;
    sifting stops by Cauchy's SD criterion (SD < 0.2, Huang et al. 1998) by
    default, at most 50 siftings per IMF.

    Parameters
    ----------
    x : array_like, 1-D
        The samples (any unit, e.g. deg/s; the IMFs are in the same unit),
        float64 or float32, any strides, a list or a pandas Series. NaN or
        inf raise ``ValueError``.
    **options
        Fields of the ``emd`` section of the configuration (see
        :func:`default_config`): ``max_siftings=50`` (cap per IMF),
        ``max_imfs=None`` (no limit), ``mirror_extrema=2``, ``stop="cauchy"``
        (default; SD 0.2) / ``"rilling"`` (theta1 0.05, theta2 0.5, alpha 0.05)
        / ``"s_number"`` (S 4) / ``"fixed"`` (10 siftings), or a dict such as
        ``stop={"rule": "s_number", "s": 3}``.

    Returns
    -------
    imfs : ndarray, shape (n_imfs, N)
        The IMFs, fastest first, in x's dtype (float32 for float32 input,
        else float64); n_imfs is 0 when x has fewer than three extrema (a
        constant, a ramp, fewer than 4 samples).
    residue : ndarray, shape (N,)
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
    a, dtype = _samples(x)
    if a.ndim != 1:
        raise ValueError(f"x must be 1-D, got shape {a.shape}; use decompose_axes for several axes")
    imfs, residue = _iemd.decompose(a, _config_json(options, "decompose", ("emd",)))
    return imfs.astype(dtype, copy=False), residue.astype(dtype, copy=False)


def decompose_axes(
    x: ArrayLike, axis: int = 0, **options: Any
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Empirical mode decomposition of each axis of a 2-D array, in parallel.

    Parameters
    ----------
    x : array_like, 2-D
        Several axes of one recording (any unit), float64 or float32, any
        strides, or a pandas DataFrame.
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
    a, dtype = _samples(x)
    if a.ndim != 2:
        raise ValueError(f"x must be 2-D, got shape {a.shape}")
    rows = _time_rows(a, axis, "decompose_axes")
    out = _iemd.decompose_axes(rows, _config_json(options, "decompose_axes", ("emd",)))
    return [(imfs.astype(dtype, copy=False), res.astype(dtype, copy=False)) for imfs, res in out]


# ------------------------------------------------------------- denoising


class IemdResult:
    """Everything the denoiser computed for one axis.

    Attributes
    ----------
    denoised : ndarray (N,)
        The denoised series, in the input's unit and dtype (float32 or
        float64).
    imfs : ndarray (n_imfs, N)
        The IMFs of the input, IMF 1 first; ``residue`` (N,) the rest; in
        the same dtype.
    j, k : int
        Screening boundaries (1-based): IMF_1..IMF_j noise (Bhattacharyya
        distance), IMF_{j+1}..IMF_k mixed, the rest signal (ACF variance).
    classes : list of str
        "noise", "mixed" or "signal" per IMF, as the scheme used them.
    bhattacharyya, acf_variance : ndarray (n_imfs,)
        The screening statistics.
    models : list of dict
        Scheme "paper": the model of each mixed IMF (checks, ACF/PACF family,
        least-squares and Yule-Walker AR(p) with phi in the convention
        x_t = sum phi_i x_{t-i} + a_t, BIC per order, whiteness, the
        state-space model with R).
    gaps_filled : list of dict
        With the option ``fill_gaps=n``: each run of NaN/inf input samples
        filled by linear interpolation, as ``{"start": index, "len": samples}``.
    chosen : str or None
        Scheme "iemd": the candidate chosen by its risk estimates
        (``candidates`` lists each with its ``cv_risk``, None where it
        was not cross-validated, and its ``sure_risk``), e.g.
        "stft_256@imf1_median": the short-time gate with 256-sample windows
        at the white level read from IMF 1.
    noise_sigma, noise_level : float, dict or None
        The white level (per sample, input unit) the chosen candidate used,
        and ``{"sigma": ..., "source": ...}``, source "imf1_median",
        "still_windows", "noise_model" or "noise_model_white".
    noise_estimates : dict or None
        Every white level estimated ("imf1_median", "still_windows",
        "noise_model", and "still_band": blind, with band-limited noise,
        the level of the band below the filter, to which the first two are
        raised), and "finest_scale" and "finest_whiteness": the level and
        whiteness of the record's second and third differences, medians
        over 8-sample windows; where the whiteness is 0.9 or more the first
        two levels are at most 1.5 times "finest_scale"), and "mid_band":
        the least noise density over fs/32 to fs/8 of the stillest windows,
        as a level (records of about 10,000 samples or more; the first two
        levels are at most 1.5 times it); "finest_power" and
        "finest_power_whiteness": the same from the means instead of the
        medians, outliers and all; and "risk_level": blind, where
        "finest_power" exceeds 1.12 times "still_windows" and
        "finest_scale" and the excess is white (spikes, heavy tails, a
        noise level that rises), the level at which the candidates' risks
        were weighed, else None.
    drift_variance : float or None
        With ``noise=``: the drift variance the model predicts a tracking
        estimate can follow over the record (input unit squared).
    noise_whiteness : float or None
        Schemes "emd" and "iemd": how white the noise of the record's
        stillest stretches is at the sample scale (1 for white noise,
        0.51-0.53 behind a gyro's on-chip low-pass at fs/5); None when the
        record is too short to tell (under about 10,000 samples).
    warnings : list of str
        What to know about this result; :func:`denoise` and :func:`iemd`
        also issue each as a ``UserWarning`` (today: blind denoising of
        band-limited noise, whose level is then read from the band below the
        filter; a noise model can do better).
    report : dict
        All of the above (and per-IMF sifting diagnostics) as plain data,
        the same as the CLI's ``--json`` report per axis.

    Example
    -------
    >>> r = iemd.iemd(np.random.default_rng(3).normal(0.0, 0.3, 4000), fs=100.0)
    >>> r.denoised.shape, len(r.classes) == r.imfs.shape[0]
    ((4000,), True)
    """

    def __init__(self, denoised: NDArray[Any], imfs: NDArray[np.float64],
                 residue: NDArray[np.float64], report: dict[str, Any]) -> None:
        self.denoised = denoised
        self.imfs = imfs
        self.residue = residue
        self.report = report
        self.scheme: str = report["scheme"]
        self.j: int = report["j"]
        self.k: int = report["k"]
        self.classes: list[str] = list(report["classes"])
        self.bhattacharyya = np.asarray(report["bhattacharyya"], dtype=np.float64)
        self.acf_variance = np.asarray(report["acf_variance"], dtype=np.float64)
        self.models: list[dict[str, Any]] = list(report["models"])
        self.candidates: list[dict[str, Any]] = list(report["candidates"])
        self.chosen: str | None = report["chosen"]
        self.noise_sigma: float | None = report["noise_sigma"]
        self.noise_level: dict[str, Any] | None = report["noise_level"]
        self.noise_estimates: dict[str, Any] | None = report["noise_estimates"]
        self.drift_variance: float | None = report["drift_variance"]
        self.gaps_filled: list[dict[str, int]] = list(report.get("gaps_filled", []))
        self.noise_whiteness: float | None = report.get("noise_whiteness")
        self.warnings: list[str] = list(report.get("warnings", []))

    def __repr__(self) -> str:
        return (f"IemdResult(scheme={self.scheme!r}, n={self.denoised.size}, "
                f"n_imfs={self.imfs.shape[0]}, j={self.j}, k={self.k}, chosen={self.chosen!r})")


def _noise_models(noise: Any, func: str) -> list[dict[str, float]] | None:
    """The ``noise=`` argument as the configuration's list of per-axis models."""
    if noise is None:
        return None
    if isinstance(noise, (str, os.PathLike)):
        with open(noise, encoding="utf-8") as f:
            text = f.read()
    elif isinstance(noise, (dict, list, tuple)):
        try:
            text = json.dumps(noise, default=_plain)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{func}() noise: {e}") from None
    else:
        raise TypeError(f"{func}() noise must be a dict (an iemd.noise_coefficients result, or N, B, K), "
                        f"a list of them, or the path of an `iemd allan --json` report; "
                        f"got {type(noise).__name__}")
    models: list[dict[str, float]] = json.loads(_iemd.parse_noise_json(text))
    return models


def _denoise_rows(x: ArrayLike, fs: Any, scheme: Any, axis: Any, options: dict[str, Any],
                  func: str, keep_imfs: bool = True
                  ) -> tuple[list[IemdResult], NDArray[np.float64], np.dtype[Any]]:
    rate = _real(fs, "fs", func)
    _str(scheme, "scheme", func)
    options = dict(options)
    if "noise" in options:
        options["noise"] = _noise_models(options["noise"], func)
    a, dtype = _samples(x)
    if a.ndim == 1:
        rows = a.reshape(1, -1)
    elif a.ndim == 2:
        rows = _time_rows(a, axis, func)
    else:
        raise ValueError(f"{func}() x must be 1-D or 2-D, got shape {a.shape}")
    opts = dict(options)
    opts["scheme"] = scheme
    # The IMFs come back only when asked for: 1.8 GB for 1e7 samples.
    # The stream's settings are no options of the offline denoiser.
    cfg = _config_json(opts, func, ("emd", "screen", "denoise"))
    out = _iemd.denoise_axes(rows, rate, cfg, keep_imfs)
    results = [IemdResult(d.astype(dtype, copy=False), imfs.astype(dtype, copy=False),
                          res.astype(dtype, copy=False), json.loads(rep))
               for d, imfs, res, rep in out]
    for k, r in enumerate(results):
        for w in r.warnings:
            where = f"axis {k}: " if len(results) > 1 else ""
            warnings.warn(f"{func}(): {where}{w}", UserWarning, stacklevel=3)
    return results, a, dtype


def denoise(x: ArrayLike, fs: float = 100.0, scheme: str = "iemd", axis: int = 0,
            **options: Any) -> NDArray[Any]:
    """Denoises a gyro signal.

    Parameters
    ----------
    x : array_like, 1-D or 2-D
        Rates (e.g. deg/s; the result is in the same unit), float64 or
        float32, any strides, a pandas Series or DataFrame; 2-D holds several
        axes of one recording (denoised in parallel). At least 64 samples per
        axis, all finite.
    fs : float, default 100.0
        Sampling rate in Hz (sets the time scales of the AR models and of the
        still-record test; the EMD itself works in samples).
    scheme : {"iemd", "paper", "emd", "ar"}, default "iemd"
        "iemd": the robust default (per-record choice by cross-validation,
        within a band of Stein unbiased risks, among gated Wiener estimators
        on the whole signal and in short-time Fourier frames, EMD interval thresholding, a whole-signal AR + RTS
        smoother, EMD partial reconstruction, the mean and the raw input);
        "paper": the paper's scheme 3 followed
        literally; "emd": traditional EMD denoising (scheme 2); "ar": AR
        model + Kalman smoother on the whole signal (scheme 1).
    axis : int, default 0
        For 2-D input, the time axis: 0 for shape (N, n_axes) (axes in
        columns, as a CSV reads), 1 for (n_axes, N).
    **options
        Configuration fields (see :func:`default_config`), e.g.
        ``smoother=False`` (causal Kalman filter; default True, the RTS
        smoother), ``ar_max_order=10``, ``threshold_c=1.0``,
        ``max_siftings=50``, ``fill_gaps=None`` (NaN or inf in ``x`` raise
        ``ValueError`` naming the first one; ``fill_gaps=n`` fills runs of
        up to n of them by linear interpolation, reported in
        :class:`IemdResult` ``gaps_filled``; a longer run raises
        ``ValueError`` naming it), ``noise=`` the sensor's noise model: the
        dict :func:`noise_coefficients` returns for a static recording of the
        same sensor (or a dict with ``n_deg_per_sqrt_h``, ``b_deg_per_h``,
        ``k_deg_per_h_1p5``; per-axis lists, or a list of dicts, for 2-D
        input), or the path of an ``iemd allan --json`` report. With it the
        white level and the bias drift come from the model; a malformed
        model, or one the record contradicts, raises ``ValueError``.

    Returns
    -------
    ndarray
        Same shape as ``x`` (a numpy array also for pandas input), in its
        dtype when float32 or float64 (else float64) and, for 2-D input, in
        its memory order (C or Fortran).

    Example
    -------
    >>> t = np.arange(6000) / 100.0
    >>> truth = 8.0 * np.sin(2 * np.pi * 0.4 * t)
    >>> x = truth + np.random.default_rng(1).normal(0.0, 0.45, t.size)
    >>> y = iemd.denoise(x, fs=100.0)
    >>> bool(np.sqrt(np.mean((y - truth) ** 2)) < np.sqrt(np.mean((x - truth) ** 2)))
    True
    """
    results, a, dtype = _denoise_rows(x, fs, scheme, axis, options, "denoise", keep_imfs=False)
    if a.ndim == 1:
        return results[0].denoised
    return _pack_columns([r.denoised for r in results], a, int(axis), dtype)


def iemd(x: ArrayLike, fs: float = 100.0, scheme: str = "iemd", axis: int = 0,
         **options: Any) -> IemdResult | list[IemdResult]:
    """Denoises like :func:`denoise` and returns everything computed.

    Parameters
    ----------
    x : array_like, 1-D or 2-D
        Rates (e.g. deg/s), as for :func:`denoise`.
    fs : float, default 100.0
        Sampling rate in Hz.
    scheme : {"iemd", "paper", "emd", "ar"}, default "iemd"
        As for :func:`denoise`.
    axis : int, default 0
        For 2-D input, the time axis.
    **options
        Configuration fields, as for :func:`denoise`.

    Returns
    -------
    IemdResult or list of IemdResult
        An :class:`IemdResult` for 1-D input, a list of them (one per axis)
        for 2-D input; its arrays in the input's dtype (float32 or float64).

    Example
    -------
    >>> x = np.random.default_rng(2).normal(0.0, 0.3, 6000)
    >>> r = iemd.iemd(x, fs=100.0, scheme="paper")
    >>> r.imfs.shape[1] == x.size and 0 <= r.j <= r.imfs.shape[0]
    True
    """
    results, a, _ = _denoise_rows(x, fs, scheme, axis, options, "iemd")
    return results[0] if a.ndim == 1 else results


def ar_fit(x: ArrayLike, order: int, method: str = "least_squares") -> tuple[NDArray[np.float64], float]:
    """Fits an AR(order) model to a series, its mean removed.

    Convention: x_t = phi_1 x_(t-1) + ... + phi_p x_(t-p) + a_t (the paper's
    Table 3 lists the polynomial coefficients, -phi).

    Parameters
    ----------
    x : array_like, 1-D
        The series (any unit, e.g. deg/s), at least 2 p + 2 finite samples.
    order : int
        The order p >= 1.
    method : {"least_squares", "yule_walker"}, default "least_squares"
        Least squares over t >= p (the paper; as statsmodels'
        ``AutoReg(trend="n")``), or Yule-Walker on the biased autocovariances
        (Levinson-Durbin; as statsmodels' ``yule_walker(method="mle")``).

    Returns
    -------
    (phi, sigma2)
        phi of shape (p,), dimensionless, and the innovation variance in the
        square of x's unit (residual sum of squares over the equations, or
        the Levinson prediction error).

    Example
    -------
    >>> phi, s2 = iemd.ar_fit(np.sin(np.arange(500) * 0.3), 2, "yule_walker")
    >>> phi.shape
    (2,)
    """
    p = _int(order, "order", "ar_fit", 1, 10_000)
    _str(method, "method", "ar_fit")
    a = _as_float64(x)
    if a.ndim != 1:
        raise ValueError(f"x must be 1-D, got shape {a.shape}")
    phi, s2 = _iemd.ar_fit(a, p, method)
    return np.asarray(phi, dtype=np.float64), float(s2)


# ------------------------------------------------------------- streaming


_REFIT_MODES = ("inline", "thread")


def _stream_option(field: str, value: Any, func: str) -> Any:
    """A stream setting, its type checked here (naming it); its range is
    checked in Rust, which names it too."""
    if field == "refit":
        mode = _str(value, field, func)
        if mode not in _REFIT_MODES:
            raise ValueError(f"{func}() refit must be one of {', '.join(_REFIT_MODES)}, got {mode!r}")
        return mode
    if field in ("fit_samples", "ar_max_order"):
        return _int(value, field, func, 0, 2**62)
    if field == "ladder":
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{func}() ladder must be a bool, got {type(value).__name__}")
        return bool(value)
    seconds = _real(value, field, func)
    if not np.isfinite(seconds):
        # JSON has no NaN or inf: refused here, naming the option.
        raise ValueError(f"{func}() {field} must be a finite number of seconds, got {seconds}")
    return seconds


def _stream_config_json(lag: Any, noise: Any, options: dict[str, Any], func: str) -> str:
    """The configuration of a stream: its lag, the ``stream`` settings given by
    name (or as ``stream={...}``), ``ar_max_order`` and the noise model."""
    fields = set(default_config()["stream"]) - {"lag"}
    opts: dict[str, Any] = {}
    for key, value in options.items():
        if key == "stream":
            if not isinstance(value, dict):
                raise TypeError(f"{func}() option 'stream' takes a dict of its fields, got {type(value).__name__}")
            for field, v in value.items():
                if field == "lag":
                    raise TypeError(f"{func}() takes the lag as its lag argument, not in stream=")
                if field not in fields:
                    raise TypeError(f"{func}() got an unexpected keyword argument stream[{field!r}]")
                opts[field] = _stream_option(field, v, func)
        elif key in fields or key == "ar_max_order":
            opts[key] = _stream_option(key, value, func)
        else:
            raise TypeError(f"{func}() got an unexpected keyword argument {key!r}")
    opts["lag"] = _stream_option("lag", lag, func)
    if noise is not None:
        opts["noise"] = _noise_models(noise, func)
    return _config_json(opts, func, ("stream", "denoise"))


class Stream:
    """A streaming denoiser for a navigation loop: push samples as they come,
    get each one back denoised a fixed lag later.

    Each axis is an AR(p) signal plus white noise; the output for sample t is
    the fixed-lag Kalman smoother's estimate from the samples up to t + lag
    (at lag 0 the causal Kalman filter), taken beside faster variants of the
    same model (gains 0.5, 0.9, 0.99, 0.999 on the observation) and slower ones
    (process noise / 16 and / 256), weighted by the evidence of their recent
    innovations, so that motion the model has not seen (a turn after a still
    start, a step) is followed rather than smoothed into a ramp, and the holds
    between steps are smoothed as a still record is; where the output's
    difference from the input is more than the models explain, it is shrunk
    towards the input (``ladder=False``: the fitted model alone). A model
    is fitted to the average periodogram of the blocks of ``fit_samples``
    samples so far and to long-memory autocovariances (time constant
    ``memory``; before the first block, to the recent ``window``) once
    ``warmup`` seconds have arrived, again at 2, 4, 8, ... times that, and
    every ``refit_every`` seconds once the step reaches it; a new model takes
    over ``handover`` seconds after the samples it was fitted on and is
    cross-faded in over ``blend`` seconds, so a change of model is no step in
    the output. Until the first model takes over (``warmup + handover``), the
    output is the input delayed by the lag. Memory and the cost of a sample
    do not grow with the stream; a refit costs a few Whittle likelihood
    scans of one block's periodogram, inside the push that starts it
    (``refit="inline"``) or on a thread (``refit="thread"``; the push
    ``handover`` later waits for it only if it has not finished): the same
    output either way. The Rust module doc of ``iemd_core::stream`` gives
    the formulas.

    The rows returned by the pushes and then by :meth:`finish`, concatenated,
    are the denoised input row for row: the push of sample t returns the
    estimate of sample t - ``lag`` (nothing during the first ``lag``
    pushes), and :meth:`finish` the last ``lag`` rows. How the input is cut
    into pushes does not change a bit of the output.

    Parameters
    ----------
    fs : float
        Sampling rate, Hz.
    axes : int
        Values per sample (e.g. 3 gyro axes), 1 or more.
    lag : float, default 0.0
        Seconds (rounded to whole samples at ``fs``) between the push of a
        sample and its output. 0 is a causal filter; a longer lag smooths
        each sample with the ones after it, nearer the offline smoother.
    noise : dict, list, str or path, optional
        The sensor's noise model, as ``noise=`` of :func:`denoise` (an
        :func:`noise_coefficients` result, a dict with ``n_deg_per_sqrt_h``,
        per-axis lists or a list of dicts, or the path of an
        ``iemd allan --json`` report): the white level R = N^2 fs is then
        taken from it instead of fitted. Default None (fitted; where the
        window's stillest stretches show a band-limited noise, an on-chip
        low-pass, the level of the band below its corner).
    **options
        The ``stream`` settings by name (their defaults are
        ``iemd.default_config()["stream"]``), times in seconds:
        ``window`` (the recent samples kept), ``warmup`` (at most
        ``window``), ``refit_every``, ``handover``, ``blend`` (``handover +
        blend`` shorter than ``warmup`` and ``refit_every``),
        ``memory`` (the autocovariances' time constant), ``fit_samples``
        (the length of the periodogram's blocks), ``ladder`` (bool),
        ``refit="inline"`` (default) or ``"thread"``; or a dict
        ``stream={...}``; and ``ar_max_order`` (AR orders 1.. that are
        tried, by BIC; default 10). An unknown keyword raises ``TypeError``;
        a value of the wrong type ``TypeError``, one out of range (or too
        short at this rate) ``ValueError``, each naming the option.

    Attributes
    ----------
    lag : int
        The lag in samples; ``lag_seconds`` is ``lag / fs``.
    axes : int
        Values per sample.
    fs : float
        Sampling rate, Hz.
    pushed : int
        Samples pushed so far.
    refits : list of int
        Per axis, the models that have taken over so far.

    Notes
    -----
    Samples are rows: :meth:`push` takes one sample (a 1-D array of
    ``axes`` values) or a block of shape (n, axes); for a 1-axis stream a
    1-D array of any length (or a scalar) is that many samples. float64 or
    float32 (or integers), any strides, lists, pandas DataFrames. The output
    is float64, shape (k, axes), k possibly 0. A non-finite value raises
    ``ValueError`` naming the sample's index in the stream and its axis,
    and the block is refused whole, leaving the stream as it was (push a
    substitute, e.g. the previous sample, to go on). A block of another
    width, or a push after :meth:`finish`, raises ``ValueError``.

    Threads: the GIL is released while a block of 2048 values or more is
    pushed and in :meth:`finish`. A push of a few samples keeps it
    (releasing it per sample would cost more than the sample), so with
    ``refit="inline"`` the push that completes a fit's samples holds it for
    the fit (10-15 ms per axis at 100 Hz: a few Whittle scans of one block's periodogram);
    ``refit="thread"`` fits on a thread of its own, without it. One stream serves one thread at a time: a call on a stream
    that another thread is pushing to raises ``RuntimeError``.

    Example
    -------
    >>> s = iemd.simulate("swing", duration=60.0, fs=100.0, seed=1)
    >>> gyro, truth = s["gyro"], s["truth"]
    >>> st = iemd.Stream(100.0, axes=1, lag=0.1)
    >>> st.lag, st.lag_seconds
    (10, 0.1)
    >>> st.push(gyro[0]).shape                  # sample 0 comes back 10 pushes later
    (0, 1)
    >>> rest = [st.push(row) for row in gyro[1:3000]]   # one sample at a time
    >>> y = np.concatenate([*rest, st.push(gyro[3000:]), st.finish()])
    >>> y.shape == gyro.shape
    True
    >>> rmse = lambda a: float(np.sqrt(np.mean((a[1500:] - truth[1500:]) ** 2)))
    >>> bool(rmse(y) < 0.5 * rmse(gyro))        # after the warm-up
    True
    """

    def __init__(self, fs: float, axes: int, lag: float = 0.0, noise: Any = None, **options: Any) -> None:
        func = "Stream"
        rate = _real(fs, "fs", func)
        n = _int(axes, "axes", func, 1, 2**32)
        self._s = _iemd.Stream(n, rate, _stream_config_json(lag, noise, options, func))
        self._axes = n

    def push(self, block: ArrayLike) -> NDArray[np.float64]:
        """Pushes one sample or a block of samples; returns the rows now ready.

        Parameters
        ----------
        block : array_like
            One sample (1-D, ``axes`` values) or rows of samples, shape
            (n, axes); for a 1-axis stream also a 1-D series or a scalar.

        Returns
        -------
        ndarray, shape (k, axes), float64
            The denoised rows that became ready, oldest first: after p pushed
            samples in all, rows up to p - 1 - ``lag`` have been returned.

        Example
        -------
        >>> st = iemd.Stream(100.0, axes=3)                  # lag 0: one row per row
        >>> st.push([0.1, -0.2, 0.3])
        array([[ 0.1, -0.2,  0.3]])
        """
        # The common case of a navigation loop (a float64 row) skips asarray.
        a = block if type(block) is np.ndarray and block.dtype == np.float64 else _as_float64(block, "block")
        if a.ndim == 0 or (a.ndim == 1 and self._axes == 1):
            a = a.reshape(-1, 1)
        elif a.ndim == 1:
            a = a.reshape(1, -1)
        elif a.ndim != 2:
            raise ValueError(f"Stream.push() takes one sample (1-D) or rows of samples (2-D), got shape {a.shape}")
        out: NDArray[np.float64] = self._s.push(a)
        return out

    def finish(self) -> NDArray[np.float64]:
        """Ends the stream and returns the last min(lag, pushed) rows, shape
        (k, axes), each smoothed with every sample after it. Pushing after
        it raises ``ValueError``; a second call returns no rows.

        Example
        -------
        >>> st = iemd.Stream(100.0, axes=2, lag=0.05)
        >>> st.push(np.zeros((3, 2))).shape, st.finish().shape
        ((0, 2), (3, 2))
        """
        out: NDArray[np.float64] = self._s.finish()
        return out

    def models(self) -> list[dict[str, Any] | None]:
        """The model in use on each axis: None during the warm-up, else a dict
        with ``phi`` (ndarray (p,), x_t = sum phi_i x_{t-i} + a_t), ``sigma2``
        (the variance of a_t), ``r`` (the white noise variance) and ``mean``
        (the level the model runs around), in the input's unit (squared for
        the variances). At lag 0 the output is then mean + the Kalman
        filter's estimate of x_t on this model (steady-state gain).

        Example
        -------
        >>> st = iemd.Stream(100.0, axes=1)
        >>> st.models()
        [None]
        """
        models: list[dict[str, Any] | None] = self._s.models()
        return models

    @property
    def lag(self) -> int:
        """The lag in samples."""
        lag: int = self._s.lag
        return lag

    @property
    def lag_seconds(self) -> float:
        """The lag in seconds (``lag / fs``)."""
        return self._s.lag / self._s.fs

    @property
    def axes(self) -> int:
        """Values per sample."""
        return self._axes

    @property
    def fs(self) -> float:
        """Sampling rate, Hz."""
        fs: float = self._s.fs
        return fs

    @property
    def pushed(self) -> int:
        """Samples pushed so far."""
        pushed: int = self._s.pushed
        return pushed

    @property
    def refits(self) -> list[int]:
        """Per axis, the models that have taken over so far."""
        refits: list[int] = self._s.refits
        return refits

    def __repr__(self) -> str:
        return f"Stream(fs={self.fs}, axes={self.axes}, lag={self.lag} samples, pushed={self.pushed})"


# ------------------------------------------------------------- instruments


def _axes_rows(x: ArrayLike, axis: Any, func: str) -> tuple[NDArray[np.float64], bool]:
    """(n_axes, N) float64 rows (a view when x is float64) from a 1-D series or
    a 2-D array with time along ``axis``, and whether the input was 1-D."""
    a = _as_float64(x)
    if a.ndim == 1:
        return a.reshape(1, -1), True
    if a.ndim == 2:
        return _time_rows(a, axis, func), False
    raise ValueError(f"{func}() x must be 1-D or 2-D, got shape {a.shape}")


def _tau_arguments(taus: str | int | ArrayLike, fs: float) -> tuple[str, list[int] | None]:
    """The tau set for Rust: a name, a number of log-spaced points, or explicit
    taus in seconds (each must be a whole number of samples at fs)."""
    if isinstance(taus, str):
        return taus, None
    if isinstance(taus, (bool, np.bool_)):
        raise TypeError("taus must be a name, an int or an array of seconds, got bool")
    if isinstance(taus, (int, np.integer)):
        if taus < 1:
            raise ValueError(f"taus: a number of log-spaced points must be positive, got {taus}")
        return str(int(taus)), None
    t = np.asarray(taus)
    if t.dtype.kind not in "fiu":
        raise TypeError(f"taus must be a name, an int or an array of seconds, got dtype {t.dtype}")
    t = t.astype(np.float64).ravel()
    m = np.rint(t * fs)
    if t.size == 0 or not np.all(np.isfinite(m)) or np.any(m < 1):
        raise ValueError("taus: explicit averaging times must be finite and at least one sample period")
    if not np.allclose(m, t * fs, rtol=1e-9, atol=1e-9):
        raise ValueError("taus: explicit averaging times must be whole multiples of 1/fs")
    return "octave", [int(v) for v in m]


def allan(
    x: ArrayLike, fs: float = 100.0, taus: str | int | ArrayLike = "octave", axis: int = 0
) -> dict[str, NDArray[Any]]:
    """Overlapping Allan deviation, O(N) per tau by cumulative sums.

    sigma^2(tau) = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 tau^2 (N - 2m + 1)),
    tau = m / fs, with x the cumulative sum of the rate samples / fs (leading 0):
    the same estimator as allantools' ``oadev(data, rate=fs, data_type="freq")``.

    Parameters
    ----------
    x : array_like
        Rate samples (deg/s for a gyro), 1-D, or 2-D with time along
        ``axis``. float64 or float32, any strides, a pandas Series or
        DataFrame.
    fs : float, default 100.0
        Sampling rate, Hz.
    taus : "octave" | "decade" | "all" | int | array_like, default "octave"
        m = 1, 2, 4, ...; 1-2-5 per decade; every m; that many log-spaced m;
        or explicit taus in seconds (whole multiples of 1/fs). m never exceeds
        (N - 1) / 2.
    axis : int, default 0
        For 2-D x, the time axis: 0 for shape (N, n_axes), 1 for (n_axes, N).

    Returns
    -------
    dict
        ``tau`` (s), ``m``, ``n_terms``, ``edf`` (white-FM equivalent degrees
        of freedom), each of shape (n_taus,); ``adev``, ``ci_low``,
        ``ci_high`` (68.3 % chi-squared bounds), in x's unit (deg/s), float64,
        of shape (n_taus,) for 1-D x, and for 2-D x the shape of x with the
        time axis replaced by the taus ((n_taus, n_axes) for axis 0);
        ``confidence``.

    Example
    -------
    >>> y = np.random.default_rng(1).standard_normal(100_000)
    >>> r = iemd.allan(y, fs=100.0)
    >>> bool(abs(r["adev"][0] - 1.0) < 0.02)
    True
    """
    rate = _real(fs, "fs", "allan")
    rows, one = _axes_rows(x, axis, "allan")
    name, samples = _tau_arguments(taus, rate)
    out: dict[str, Any] = _iemd.allan(rows, rate, name, samples)
    for key in ("adev", "ci_low", "ci_high"):
        out[key] = out[key][0] if one else np.ascontiguousarray(np.moveaxis(out[key], -1, int(axis)))
    return out


def noise_coefficients(
    x: ArrayLike, fs: float = 100.0, taus: str | int | ArrayLike = "octave", axis: int = 0
) -> dict[str, Any]:
    """The five IEEE Std 952 coefficients and the slope readings.

    Weighted least squares of sigma^2(tau) = sum_{n=-2..2} C_n tau^n on the
    overlapping Allan variance at ``taus``: Q = sqrt(C_-2/3) deg,
    N = sqrt(C_-1) deg/h^0.5, B = sqrt(C_0)/0.6643 deg/h, K = sqrt(3 C_1)
    deg/h^1.5, R = sqrt(2 C_2) deg/h^2 (rates in deg/s converted to deg/h).
    A term whose C_n comes out negative is not identified: ``None``.

    Parameters
    ----------
    x : array_like
        Rate samples in deg/s, 1-D, or 2-D with time along ``axis``; as for
        :func:`allan`.
    fs : float, default 100.0
        Sampling rate, Hz.
    taus : "octave" | "decade" | "all" | int | array_like, default "octave"
        The averaging times fitted, as for :func:`allan`.
    axis : int, default 0
        For 2-D x, the time axis.

    Returns
    -------
    dict
        ``q_deg``, ``n_deg_per_sqrt_h``, ``b_deg_per_h``, ``k_deg_per_h_1p5``,
        ``r_deg_per_h2``, ``c`` (C_-2..C_2 in (deg/s)^2 s^n), ``n_taus``,
        ``from_tau_s`` (the shortest tau fitted: where the sensor low-passes
        its output on chip, the start of the curve, which rises below the
        white-noise line, is left out) and
        ``readings`` (N on the -1/2 line at tau = 1 s, B = minimum / 0.6643,
        with ``b_floor_reached`` False when it is only an upper bound, K on
        the +1/2 line at tau = 3 s, with the taus they were read at), and
        ``lines``: the narrow-band components above the noise floor (a spur,
        a vibration), a list of ``{"f_lo_hz", "f_hi_hz", "variance"}``
        (variance in (deg/s)^2); ``noise=`` counts them as noise.
        For 2-D x every value is a list with one entry per axis.

    Example
    -------
    >>> s = iemd.simulate("static", preset="3dm-10a", duration=600.0, seed=1)
    >>> c = iemd.noise_coefficients(s["gyro"][:, 0], fs=s["fs"])
    >>> round(c["n_deg_per_sqrt_h"], 1)                 # 1.8 deg/h^0.5 went in
    1.8
    """
    rate = _real(fs, "fs", "noise_coefficients")
    rows, one = _axes_rows(x, axis, "noise_coefficients")
    name, samples = _tau_arguments(taus, rate)
    per_axis = json.loads(_iemd.noise_coefficients_json(rows, rate, name, samples))
    flat = [{**a["coefficients"], "readings": a["readings"], "lines": a["lines"]} for a in per_axis]
    if one:
        return flat[0]
    merged: dict[str, Any] = {k: [f[k] for f in flat] for k in flat[0] if k != "readings"}
    merged["readings"] = {k: [f["readings"][k] for f in flat] for k in flat[0]["readings"]}
    return merged


_PROFILES = ("static", "rotation", "swing", "sweep", "vehicle")


def simulate(
    profile: str = "static",
    preset: str = "3dm-10a",
    duration: float = 60.0,
    fs: float | None = None,
    seed: int = 0,
    axes: int | None = None,
    *,
    amplitude: float = 10.0,
    frequency: float = 0.4,
) -> dict[str, Any]:
    """A seeded gyro recording with known truth (same seed, same bits everywhere).

    Parameters
    ----------
    profile : "static" | "rotation" | "swing" | "sweep" | "vehicle", default "static"
        Zero rate; constant ``amplitude`` deg/s; ``amplitude`` sin(2 pi ``frequency`` t);
        a logarithmic chirp 0.01-5 Hz of ``amplitude``; a 3-axis drive on flat
        ground (north-east-down frame, body forward-right-down).
    preset : "3dm-10a" | "imu-200a" | "tactical" | "consumer", default "3dm-10a"
        Sensor error model (ARW, bias instability, rate random walk,
        quantisation, bias, scale factor).
    duration : float, default 60.0
        Seconds; round(duration * fs) samples.
    fs : float, optional
        Hz; default the preset's (100, 300, 200 Hz).
    seed : int, default 0
        Noise seed (each axis and term has its own stream).
    axes : int, optional
        Gyro axes, 1-3; default 1, and 3 for the vehicle (which needs 3).
    amplitude : float, default 10.0
        deg/s: the constant rate, the swing's or the sweep's amplitude.
    frequency : float, default 0.4
        Hz: the swing's frequency.

    Returns
    -------
    dict
        ``time`` (N,) s; ``truth`` and ``gyro`` (N, axes) deg/s; ``fs``. The
        vehicle adds ``truth_accel`` and ``accel`` (N, 3) specific force m/s^2,
        ``position`` (N, 3) m, ``velocity`` (N, 3) m/s (north, east, down) and
        ``attitude`` (N, 3) roll, pitch, yaw in deg.

    Example
    -------
    >>> s = iemd.simulate("swing", duration=10.0, fs=100.0, seed=1, axes=3)
    >>> s["gyro"].shape, s["truth"].shape
    ((1000, 3), (1000, 3))
    >>> round(float(s["truth"].max()), 2)               # 10 deg/s amplitude
    10.0
    >>> v = iemd.simulate("vehicle", preset="tactical", duration=60.0, fs=50.0)
    >>> sorted(k for k in v if k not in ("fs", "time"))
    ['accel', 'attitude', 'gyro', 'position', 'truth', 'truth_accel', 'velocity']
    """
    _str(profile, "profile", "simulate")
    _str(preset, "preset", "simulate")
    if profile not in _PROFILES:
        raise ValueError(f"profile must be one of {', '.join(_PROFILES)}, got {profile!r}")
    duration = _real(duration, "duration", "simulate")
    rate = None if fs is None else _real(fs, "fs", "simulate")
    amplitude = _real(amplitude, "amplitude", "simulate")
    frequency = _real(frequency, "frequency", "simulate")
    spec: dict[str, Any] = {"profile": profile}
    if profile == "rotation":
        spec["rate_deg_per_s"] = amplitude
    elif profile == "swing":
        spec.update(amplitude_deg_per_s=amplitude, frequency_hz=frequency)
    elif profile == "sweep":
        spec.update(amplitude_deg_per_s=amplitude, f0_hz=0.01, f1_hz=5.0)
    n_axes = (3 if profile == "vehicle" else 1) if axes is None else _int(axes, "axes", "simulate", 1, 3)
    seed = _int(seed, "seed", "simulate", 0, 2**64 - 1)
    out: dict[str, Any] = _iemd.simulate(json.dumps(spec), preset, duration, rate, seed, n_axes)
    return out



def __dir__() -> list[str]:
    """The public API (``__all__``) and the module's dunder attributes, not the
    names the implementation imports (``np``, ``json``, ``Any``, ...)."""
    dunders = {n for n in globals() if n.startswith("__") and n.endswith("__")}
    return sorted(set(__all__) | dunders)
