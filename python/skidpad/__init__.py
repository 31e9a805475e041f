"""skidpad — bifurcation analysis and active-steering control of a single-track car.

A thin Python layer over the Rust library: every function is one library call, its results
NumPy arrays (and pandas DataFrames on request), its numbers the same as the command line's
JSON for the same inputs. Units are SI throughout: angles in rad, yaw rate in rad/s, speed in
m/s, forces in N, time in s.

    >>> import skidpad
    >>> car = skidpad.Car.paper("lfr")
    >>> b = skidpad.continuation(car, window=(-0.1, 0.1))
    >>> [round(p.param, 6) for p in b.special("LP")]
    [-0.015841, 0.015841]
    >>> run = skidpad.simulate(car, "step:0.03", controller="mcs", t_end=4.0)
    >>> run.status
    'completed'

Errors are :class:`skidpad.errors.SkidpadError`; bad input is
:class:`skidpad.errors.InvalidInputError` (also a ``ValueError``).
"""

from __future__ import annotations

import functools
import io
import json
import os
import tempfile
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _skidpad
from ._skidpad import Car
from .errors import InvalidInputError, NumericalError, SkidpadError

__version__ = _skidpad.version()

__all__ = [
    "Car",
    "Branch",
    "SpecialPoint",
    "FoldCurve",
    "Portrait",
    "Run",
    "Mcs",
    "PI",
    "LQR",
    "continuation",
    "fold_curves",
    "cycles",
    "stability_region",
    "portrait",
    "simulate",
    "iso4138",
    "iso7401",
    "sine_with_dwell",
    "sweep",
    "SkidpadError",
    "InvalidInputError",
    "NumericalError",
]


def _f64(b: bytes, shape=None) -> np.ndarray:
    # A copy: writable like every other array of the package (the buffer is a few kB).
    a = np.frombuffer(b, dtype=np.float64).copy()
    return a.reshape(shape) if shape is not None else a


def _native(fn, *args, **kwargs):
    """Calls the extension, turning its argument-conversion errors (TypeError, OverflowError)
    into InvalidInputError with the same message."""
    try:
        return fn(*args, **kwargs)
    except SkidpadError:
        raise
    except (TypeError, OverflowError) as e:
        raise InvalidInputError(str(e)) from None


def _pair(v, name: str):
    """A (lo, hi) pair from any 2-sequence or array of numbers, or None."""
    if v is None:
        return None
    try:
        a = [float(x) for x in np.asarray(v, dtype=float).ravel()]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: expected two numbers (lo, hi)") from None
    if len(a) != 2:
        raise InvalidInputError(f"{name}: expected two numbers (lo, hi), got {len(a)}")
    return (a[0], a[1])


def _complex(pairs) -> np.ndarray:
    return np.array([complex(re, im) for re, im in pairs], dtype=complex)


@dataclass(frozen=True, eq=False)
class SpecialPoint:
    """A located special point of a branch (MATCONT's labels: LP fold, H Hopf, BP branch
    point, BT Bogdanov–Takens; BP? an unconfirmed branch point)."""

    label: str
    #: Value of the free parameter.
    param: float
    #: State by name (beta [rad], r [rad/s] for the car).
    state: Dict[str, float]
    #: Eigenvalues of the Jacobian at the point.
    eigenvalues: np.ndarray
    #: LP: the normal-form coefficient a; H: the first Lyapunov coefficient l1; else None.
    normal_form: Optional[float]
    #: Hopf frequency [rad/s] (H only).
    frequency: Optional[float]
    #: Residual of the located point.
    residual: float
    #: Index of the point in the branch's arrays.
    index: int
    #: "located" or "bracketed".
    status: str
    #: What the point means for the car.
    meaning: Optional[str] = None
    #: Unstable eigenvalues just before and just after the point along the branch.
    unstable_before: Optional[int] = None
    unstable_after: Optional[int] = None
    #: At a BP/BT: the tangent of the crossing branch.
    second_tangent: Optional[List[float]] = None

    @classmethod
    def _from(cls, d: dict) -> "SpecialPoint":
        return cls(
            label=d["label"],
            param=d["param"],
            state=dict(d["state"]),
            eigenvalues=_complex(d["eigenvalues"]),
            normal_form=d.get("normal_form"),
            frequency=d.get("frequency"),
            residual=d["residual"],
            index=d["index"],
            status=d["status"],
            meaning=d.get("meaning"),
            unstable_before=d.get("unstable_before"),
            unstable_after=d.get("unstable_after"),
            second_tangent=d.get("second_tangent"),
        )


class Branch:
    """A branch of equilibria in one free parameter.

    Arrays (``n`` points of ``k`` states): ``param`` (n,), ``states`` (n, k) in the order of
    ``state_names``, ``stable`` (n,) bool, ``eigenvalues`` (n, k) complex (sorted by decreasing
    real part), ``arclength`` (n,); ``labels`` (n,) the special point's label or None;
    ``special_points``; ``stop_reason`` (text) and ``stop_reasons`` (per direction);
    ``stats`` (Newton iterations, Jacobians, RHS evaluations, wall time).
    """

    def __init__(self, raw: dict):
        n, k = raw["n"], raw["k"]
        self.param_name: str = raw["param_name"]
        self.state_names: List[str] = list(raw["state_names"])
        self.param = _f64(raw["param"])
        self.states = _f64(raw["states"], (n, k))
        # Filled in place: the parts exactly as sent (no temporaries for `re + 1j*im`).
        self.eigenvalues = np.empty((n, k), dtype=np.complex128)
        self.eigenvalues.real = np.frombuffer(raw["eig_re"], dtype=np.float64).reshape(n, k)
        self.eigenvalues.imag = np.frombuffer(raw["eig_im"], dtype=np.float64).reshape(n, k)
        self.arclength = _f64(raw["arclength"])
        self.stable = np.frombuffer(raw["stable"], dtype=np.uint8).astype(bool)
        self.labels: List[Optional[str]] = list(raw["labels"])
        self.stop_reason: str = raw["stop_reason"]
        # The documents below are parsed on first use (`special_points`, `stop_reasons`,
        # `stats`): most calls never read them. With the eigenvalues filled in place, the
        # call's cost over the Rust fell from 58-66 to 34-40 us (python/bench/overhead.py).
        self._special_points_json: str = raw["special_points"]
        self._stop_reasons_json: str = raw["stop_reasons"]
        self._stats_json: str = raw["stats"]

    @functools.cached_property
    def special_points(self) -> List[SpecialPoint]:
        """The located special points, in branch order."""
        return [SpecialPoint._from(d) for d in json.loads(self._special_points_json)]

    @functools.cached_property
    def stop_reasons(self) -> dict:
        """Why each direction stopped (``forward``, ``backward``)."""
        return json.loads(self._stop_reasons_json)

    @functools.cached_property
    def stats(self) -> dict:
        """Newton iterations, Jacobians, RHS evaluations, wall time."""
        return json.loads(self._stats_json)

    def __len__(self) -> int:
        return len(self.param)

    def __repr__(self) -> str:
        sp = ", ".join(f"{p.label} {self.param_name}={p.param:.6g}" for p in self.special_points)
        return f"<Branch in {self.param_name}: {len(self)} points; {sp or 'no special points'}>"

    def state(self, name: str) -> np.ndarray:
        """The column of state ``name`` (e.g. ``"beta"``, ``"r"``)."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise InvalidInputError(f"state {name!r}: expected one of {self.state_names}") from None

    def special(self, label: str) -> List[SpecialPoint]:
        """The special points with ``label`` (``"LP"``, ``"H"``, ``"BP"``, ``"BT"``)."""
        return [p for p in self.special_points if p.label == label]

    def to_pandas(self):
        """The points as a DataFrame: the parameter, one column per state, ``stable``,
        ``arclength``, ``label`` and the eigenvalues (``eig1``, ... complex)."""
        import pandas as pd

        cols = {self.param_name: self.param}
        for j, name in enumerate(self.state_names):
            cols[name] = self.states[:, j]
        cols["stable"] = self.stable
        cols["arclength"] = self.arclength
        cols["label"] = self.labels
        for j in range(self.eigenvalues.shape[1]):
            cols[f"eig{j + 1}"] = self.eigenvalues[:, j]
        return pd.DataFrame(cols)

    def plot(self, ax=None, state: Optional[str] = None):
        """Draws ``state`` (default the last, r for the car) against the parameter: stable
        solid, unstable dashed, special points marked and labelled. Needs matplotlib."""
        plt = _pyplot()
        if ax is None:
            _, ax = plt.subplots()
        name = state or self.state_names[-1]
        y = self.state(name)
        x = self.param
        start = 0
        for i in range(1, len(x) + 1):
            if i == len(x) or self.stable[i] != self.stable[start]:
                seg = slice(start, min(i + 1, len(x)))
                ax.plot(
                    x[seg],
                    y[seg],
                    color="C0",
                    linestyle="-" if self.stable[start] else "--",
                )
                start = i
        j = self.state_names.index(name)
        for p in self.special_points:
            v = list(p.state.values())[j]
            ax.plot([p.param], [v], "o", color="C3")
            ax.annotate(p.label, (p.param, v), textcoords="offset points", xytext=(4, 4))
        ax.set_xlabel(_axis(self.param_name))
        ax.set_ylabel(_axis(name))
        return ax


def _axis(name: str) -> str:
    return {
        "delta": "δ [rad]",
        "speed": "V [m/s]",
        "mu": "μ [-]",
        "beta": "β [rad]",
        "r": "r [rad/s]",
        "alpha_r": "α_r [rad]",
        "alpha_r_dot": "α_r' [rad/s]",
    }.get(name, name)


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - optional dependency
        raise ImportError("plotting needs matplotlib: pip install matplotlib") from e
    return plt


def continuation(
    car: Car,
    model: str = "full",
    param: str = "delta",
    window: Optional[Tuple[float, float]] = None,
    *,
    delta: float = 0.0,
    speed: Optional[float] = None,
    mu: float = 1.0,
    start: Optional[Tuple[float, float]] = None,
    at: Optional[float] = None,
    settle: Optional[float] = None,
    max_points: Optional[int] = None,
    ds: Optional[float] = None,
    ds_max: Optional[float] = None,
) -> Branch:
    """The car's equilibria continued in ``param`` (``"delta"`` [rad], ``"speed"`` [m/s] or
    ``"mu"`` [-]) over ``window`` (default: delta (-0.1, 0.1), speed (5, 60), mu (0.2, 1.5)),
    as ``skidpad continue`` does. ``model``: ``full`` (a), ``linear-slip`` (b),
    ``linear-front`` (c), ``canonical`` (d). The fixed parameters (not the free one): ``delta``
    [rad], ``speed`` (default the car's), ``mu`` (a multiplier of the car's). By default the
    branch starts at straight-ahead driving; ``start=(beta, r)`` with ``at`` (the free
    parameter's value, default where straight-ahead driving starts) starts from any equilibrium
    (Newton), and ``settle`` [s] from the end of a simulation from there."""
    raw = _native(
        _skidpad.continuation,
        car,
        model=model,
        param=param,
        window=_pair(window, "window"),
        delta=delta,
        speed=speed,
        mu=mu,
        start=start,
        at=at,
        settle=settle,
        max_points=max_points,
        ds=ds,
        ds_max=ds_max,
    )
    return Branch(raw)


class FoldCurve:
    """A curve of folds (LP) in two parameters: the stability boundary in (delta, second).
    ``params`` (n, 2), ``states`` (n, k), ``special_points`` (CP cusp, BT), ``stop_reason``,
    ``stats``."""

    def __init__(self, d: dict):
        pts = d["points"]
        self.param_names: List[str] = list(pts[0]["params"].keys()) if pts else []
        self.state_names: List[str] = list(pts[0]["state"].keys()) if pts else []
        self.params = np.array([list(p["params"].values()) for p in pts], dtype=float)
        self.states = np.array([list(p["state"].values()) for p in pts], dtype=float)
        self.special_points: List[dict] = d["special_points"]
        self.stop_reason: str = d["stop_reason"]
        self.stats: dict = d["stats"]

    def __len__(self) -> int:
        return len(self.params)

    def __repr__(self) -> str:
        return f"<FoldCurve in {tuple(self.param_names)}: {len(self)} points>"

    def to_pandas(self):
        """The points as a DataFrame: both parameters and the states."""
        import pandas as pd

        cols = {n: self.params[:, j] for j, n in enumerate(self.param_names)}
        cols.update({n: self.states[:, j] for j, n in enumerate(self.state_names)})
        return pd.DataFrame(cols)


def fold_curves(
    car: Car,
    second: str = "speed",
    window: Optional[Tuple[float, float]] = None,
    delta_window: Optional[Tuple[float, float]] = None,
    model: str = "full",
) -> List[FoldCurve]:
    """The fold curves in (delta, ``second``) from every LP of the car's diagram (``second``:
    ``"speed"`` [m/s] or ``"mu"``; ``window`` default (5, 60) m/s or (0.2, 1.5);
    ``delta_window`` default ± the actuator's angle limit), as ``skidpad map`` computes them."""
    docs = json.loads(
        _native(
            _skidpad.fold_curves,
            car,
            second=second,
            window=_pair(window, "window"),
            delta_window=_pair(delta_window, "delta_window"),
            model=model,
        )
    )
    return [FoldCurve(d) for d in docs]


def cycles(
    car: Car,
    param: str = "speed",
    window: Optional[Tuple[float, float]] = None,
    *,
    gain: Optional[float] = None,
    preview: Optional[float] = None,
    delay: Optional[float] = None,
    lag: Optional[float] = None,
    pade: Optional[int] = None,
    radius: Optional[float] = None,
    ntst: int = 30,
    ncol: int = 4,
    max_points: int = 400,
) -> dict:
    """The limit cycles of the car with a path-following driver, as ``skidpad cycles``: the
    equilibria in ``param`` (``"speed"``, ``"gain"``, ``"preview"``, ``"delay"``, ``"lag"``,
    ``"mu"`` or ``"curvature"``) over ``window``, and the branch of cycles born at each Hopf
    point. Driver values (``gain`` [rad/m], ``preview`` [m], ``delay`` [s], ``lag`` [s],
    ``pade`` order) default to the car file's ``[driver]``, else the default driver;
    ``radius`` [m] follows a circle instead of a straight line. Returns the document of
    ``cycles --json``; each entry of ``cycles`` gains ``table``, a pandas DataFrame of its
    orbits (parameter, period, L2 norm, each state's min and max, stability, largest
    non-trivial Floquet multiplier)."""
    import pandas as pd

    d = json.loads(
        _native(
            _skidpad.cycles,
            car,
            param=param,
            window=_pair(window, "window"),
            gain=gain,
            preview=preview,
            delay=delay,
            lag=lag,
            pade=pade,
            radius=radius,
            ntst=ntst,
            ncol=ncol,
            max_points=max_points,
        )
    )
    names = d["state_names"]
    for c in d["cycles"]:
        pts = c["points"]
        cols: Dict[str, Any] = {
            d["param_name"]: np.array([p["param"] for p in pts]),
            "period": np.array([p["period"] for p in pts]),
            "l2_norm": np.array([p["l2_norm"] for p in pts]),
        }
        for n in names:
            cols[f"{n}_min"] = np.array([p["min"][n] for p in pts])
            cols[f"{n}_max"] = np.array([p["max"][n] for p in pts])
        cols["stable"] = np.array([p["stable"] for p in pts], dtype=bool)
        cols["max_multiplier"] = np.array([p["max_multiplier"] for p in pts])
        cols["label"] = [p["label"] or "" for p in pts]
        c["table"] = pd.DataFrame(cols)
    return d


def stability_region(
    car: Car,
    second: str = "speed",
    window: Optional[Tuple[float, float]] = None,
    delta_window: Optional[Tuple[float, float]] = None,
    grid: int = 41,
    model: str = "full",
) -> dict:
    """The stability region of the branch from straight-ahead driving on a grid of ``grid``
    values of ``second`` (``"speed"`` [m/s] or ``"mu"``), as ``skidpad map``: the document's
    ``rows`` (per value: ``straight_ahead_stable``, the ``lower`` and ``upper`` edges with
    ``delta`` [rad] and ``kind`` LP/H/BP/BT/bracketed/window_end), ``bounded_by``, ``empty``;
    and, added here, ``value``, ``lower_delta`` and ``upper_delta`` as NumPy arrays (NaN where
    there is no edge)."""
    d = json.loads(
        _native(
            _skidpad.stability_region,
            car,
            second=second,
            window=_pair(window, "window"),
            delta_window=_pair(delta_window, "delta_window"),
            grid=grid,
            model=model,
        )
    )
    rows = d["rows"]
    d["value"] = np.array([r["value"] for r in rows], dtype=float)
    for side in ("lower", "upper"):
        d[side + "_delta"] = np.array(
            [r[side]["delta"] if r[side] else np.nan for r in rows], dtype=float
        )
    return d


class Portrait:
    """The phase portrait in (beta, r) at a fixed steering angle.

    ``equilibria``: list of dicts (``state`` array (beta, r), ``type``, ``eigenvalues``);
    ``separatrices``: list of dicts (``saddle`` index, ``stable`` bool, ``points`` (m, 2));
    ``basin``: (grid, grid) bool, ``basin[i, j]`` for r-cell ``i``, beta-cell ``j``, True where
    the cell centre converges to the stable equilibrium; ``basin_fraction`` of the window and
    ``basin_area`` [rad²/s]; ``window`` ((beta_lo, beta_hi), (r_lo, r_hi))."""

    def __init__(self, d: dict, delta: float):
        self.delta = delta
        self.window = tuple(tuple(w) for w in d["window"])
        self.equilibria = [
            {
                "state": np.array(e["state"], dtype=float),
                "type": e["kind"],
                "eigenvalues": _complex((x["re"], x["im"]) for x in e["eigenvalues"]),
            }
            for e in d["equilibria"]
        ]
        self.separatrices = [
            {
                "saddle": s["saddle"],
                "stable": s["stable"],
                "points": np.array(s["points"], dtype=float).reshape(-1, 2),
            }
            for s in d["separatrices"]
        ]
        b = d["basin"]
        g = b["grid"]
        self.basin = np.array(b["cells"], dtype=bool).reshape(g, g) if b["cells"] else np.zeros((g, g), bool)
        self.basin_fraction: float = b["fraction"]
        self.basin_area: float = b["area"]
        self.stable_index: Optional[int] = d.get("stable_index")

    def __repr__(self) -> str:
        kinds = ", ".join(e["type"] for e in self.equilibria)
        return f"<Portrait at delta={self.delta}: {kinds}; basin {100 * self.basin_fraction:.1f} %>"

    def plot(self, ax=None):
        """Basin shaded, separatrices, equilibria. Needs matplotlib."""
        plt = _pyplot()
        if ax is None:
            _, ax = plt.subplots()
        (b0, b1), (r0, r1) = self.window
        ax.imshow(
            self.basin,
            origin="lower",
            extent=(b0, b1, r0, r1),
            aspect="auto",
            cmap="Greens",
            alpha=0.35,
        )
        for s in self.separatrices:
            ax.plot(s["points"][:, 0], s["points"][:, 1], "-" if s["stable"] else "--", color="C1")
        for e in self.equilibria:
            ax.plot(*e["state"], "o", color="C3")
        ax.set_xlim(b0, b1)
        ax.set_ylim(r0, r1)
        ax.set_xlabel("β [rad]")
        ax.set_ylabel("r [rad/s]")
        return ax


def portrait(
    car: Car,
    delta: float,
    window: Tuple[Tuple[float, float], Tuple[float, float]] = ((-0.3, 0.3), (-0.6, 0.6)),
    grid: int = 80,
    t_end: float = 20.0,
) -> Portrait:
    """The phase portrait at steering ``delta`` [rad]: equilibria, separatrices, and the basin
    of the stable steady turn on a ``grid`` × ``grid`` mesh of ``window``; ``t_end`` [s] is the
    integration time of each cell and separatrix."""
    w = (_pair(window[0], "window[0]"), _pair(window[1], "window[1]"))
    d = json.loads(_native(_skidpad.portrait, car, delta, window=w, grid=grid, t_end=t_end))
    return Portrait(d, delta)


class Run:
    """A simulated manoeuvre: the document of ``skidpad simulate --json``.

    ``status`` (``completed``, ``lost_control``, ``spun``, ``failed``), ``spin_time``,
    ``lost_control_at``, ``t_final``, ``final_state``, ``peak_delta_f`` [rad],
    ``peak_delta_f_rate`` [rad/s], ``saturated_time`` [s], ``rms_tracking``, ``controller``,
    ``series`` (dict of arrays: t, beta, r, delta, delta_f, X, Y and, with a controller,
    beta_ref, r_ref; with MCS k1, k2, k_r), ``stats``; ``doc`` the whole JSON document. The
    series are also attributes: ``run.t``, ``run.beta``, ..."""

    def __init__(self, doc: dict):
        self.doc = doc
        self.series: Dict[str, np.ndarray] = {
            k: np.asarray(v, dtype=float) for k, v in doc["series"].items()
        }
        for k in (
            "status",
            "spin_time",
            "lost_control_at",
            "failure",
            "t_final",
            "final_state",
            "peak_delta_f",
            "peak_delta_f_rate",
            "saturated_time",
            "rms_tracking",
            "controller",
            "actuator",
            "baseline",
            "stats",
        ):
            setattr(self, k, doc.get(k))

    def __getattr__(self, name: str):
        series = self.__dict__.get("series", {})
        if name in series:
            return series[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"<Run {self.status} at t={self.t_final:g} s, controller {self.controller}>"

    def to_pandas(self):
        """The series as a DataFrame indexed by time."""
        import pandas as pd

        return pd.DataFrame(self.series).set_index("t")

    def plot(self, fig=None):
        """β(t), r(t), δ_f(t) (with the driver's δ) and the path at equal scales, on a new
        figure (or on ``fig``, cleared first). Needs matplotlib."""
        plt = _pyplot()
        if fig is None:
            fig = plt.figure(figsize=(10, 7))
        else:
            fig.clear()
        axs = fig.subplots(2, 2)
        s = self.series
        axs[0, 0].plot(s["t"], s["beta"])
        axs[0, 0].set(xlabel="t [s]", ylabel="β [rad]", title="sideslip")
        axs[0, 1].plot(s["t"], s["r"])
        if "r_ref" in s:
            axs[0, 1].plot(s["t"], s["r_ref"], "--", label="target")
            axs[0, 1].legend()
        axs[0, 1].set(xlabel="t [s]", ylabel="r [rad/s]", title="yaw rate")
        axs[1, 0].plot(s["t"], s["delta_f"], label="applied δ_f")
        axs[1, 0].plot(s["t"], s["delta"], ":", color="k", label="driver δ")
        axs[1, 0].legend()
        axs[1, 0].set(xlabel="t [s]", ylabel="δ [rad]", title="front-wheel angle")
        axs[1, 1].plot(s["X"], s["Y"])
        axs[1, 1].set_aspect("equal", adjustable="datalim")
        axs[1, 1].set(xlabel="X [m]", ylabel="Y [m]", title="path")
        fig.tight_layout()
        return fig


@dataclass(frozen=True)
class Mcs:
    """MCS active steering (the paper's controller) with its settings; ``None`` keeps the
    default (``reference`` "linear", ``alpha`` 1e5, ``beta_w`` 6e3, ``sigma`` 0, ``c_e`` from
    ``P``, ``plant`` "real")."""

    reference: Optional[str] = None
    alpha: Optional[float] = None
    beta_w: Optional[float] = None
    sigma: Optional[float] = None
    c_e: Optional[Sequence[float]] = None
    plant: Optional[str] = None

    def _options(self) -> dict:
        return {"controller": "mcs", **_set(self)}


@dataclass(frozen=True)
class PI:
    """Yaw-rate tracking with feedforward and PI feedback: ``kp`` [s] (0.3), ``ki`` (3),
    ``yaw_limit`` (a fraction of the friction limit, 0.85, or "none")."""

    kp: Optional[float] = None
    ki: Optional[float] = None
    yaw_limit: Optional[Union[float, str]] = None

    def _options(self) -> dict:
        return {"controller": "pi", **_set(self)}


@dataclass(frozen=True)
class LQR:
    """LQR with integral action: ``q`` = (q_beta, q_r, q_zeta) (2500, 400, 2500), ``r`` (400),
    ``yaw_limit`` as for :class:`PI`."""

    q: Optional[Sequence[float]] = None
    r: Optional[float] = None
    yaw_limit: Optional[Union[float, str]] = None

    def _options(self) -> dict:
        o = _set(self)
        if "q" in o:
            o["lqr_q"] = o.pop("q")
        if "r" in o:
            o["lqr_r"] = o.pop("r")
        return {"controller": "lqr", **o}


def _set(obj) -> dict:
    return {k: v for k, v in obj.__dict__.items() if v is not None}


def _controller_options(options: dict) -> dict:
    """Expands ``controller=Mcs(...) | PI(...) | LQR(...)`` (or None) into the options."""
    c = options.get("controller")
    if isinstance(c, (Mcs, PI, LQR)):
        rest = {k: v for k, v in options.items() if k != "controller"}
        own = c._options()
        both = sorted(set(rest) & set(own))
        if both:
            raise InvalidInputError(f"{', '.join(both)}: given both in the controller and as an option")
        return {**rest, **own}
    if c is None and "controller" in options:
        return {k: v for k, v in options.items() if k != "controller"}
    return options


def _steer_arg(steer):
    if isinstance(steer, str):
        return steer
    if isinstance(steer, tuple) and len(steer) == 2:
        t, d = (np.asarray(a, dtype=float) for a in steer)
        if t.shape != d.shape or t.ndim != 1:
            raise InvalidInputError("steer: expected (t, delta) arrays of one and the same length")
        return list(zip(t.tolist(), d.tolist()))
    raise InvalidInputError(
        "steer: expected a program (\"step:0.03\", \"ramp:A,D\", \"sine:A,F\", \"file:PATH.csv\") or a tuple (t, delta) of arrays"
    )


def simulate(car: Car, steer: Union[str, Tuple[Sequence[float], Sequence[float]]], **options: Any) -> Run:
    """One manoeuvre from rest, as ``skidpad simulate``. ``steer``: a program (``"step:0.03"``,
    ``"step:2deg@0.5"``, ``"step:30hw"``, ``"ramp:A,D"``, ``"sine:A,F"``, ``"file:PATH.csv"``) or
    ``(t, delta)`` arrays (piecewise linear) [s, rad].

    Options (all optional; the command line's, with underscores): ``controller`` (None or
    "none", "mcs", "pi", "lqr", or :class:`Mcs`, :class:`PI`, :class:`LQR` with their settings), ``plant`` ("real", "canonical", "untransformed"), ``reference``,
    ``t_end`` [s] (4), ``dt`` [s] (0.01), ``rtol``, ``atol``, ``method`` ("dop853",
    "dopri5"), ``max_steps``; MCS: ``alpha``, ``beta_w``, ``sigma``, ``c_e``; PI: ``kp`` [s],
    ``ki``; LQR: ``lqr_q`` (3 weights), ``lqr_r``; PI/LQR: ``yaw_limit`` (fraction or
    "none"); actuator: ``actuator`` ("limited", "ideal"), ``max_steer`` [rad],
    ``max_steer_rate`` [rad/s], ``actuator_lag`` [s], ``anti_windup`` ("conditional",
    "none"); ``sideslip_limit`` [rad]. An option that would not act is an
    :class:`InvalidInputError`. A numerical failure is a run with ``status == "failed"``."""
    doc, warns = _native(_skidpad.simulate, car, _steer_arg(steer), **_controller_options(options))
    for w in warns:
        warnings.warn(w, stacklevel=2)
    return Run(json.loads(doc))


def iso4138(car: Car, max_steer: Optional[float] = None) -> dict:
    """ISO 4138 steady-state circular driving from the branch (the document of
    ``skidpad test iso4138 --json``): ``understeer_gradient`` (``rad_per_m_s2``,
    ``deg_per_g``, ``linear_formula_rad_per_m_s2``), ``characteristic_speed`` or
    ``critical_speed`` [m/s], ``max_a_y`` [m/s²], ``turns`` (list of steady turns: delta,
    beta, r, a_y, steer_gradient, understeer_gradient, sideslip_gradient) and, added here,
    ``turns_arrays`` (the same as NumPy arrays). ``max_steer`` [rad]: the steer sweep's end
    (default the actuator's angle limit)."""
    d = json.loads(_native(_skidpad.iso4138, car, max_steer=max_steer))
    keys = ["delta", "beta", "r", "a_y", "steer_gradient", "understeer_gradient", "sideslip_gradient"]
    d["turns_arrays"] = {k: np.array([t[k] for t in d["turns"]], dtype=float) for k in keys}
    return d


def iso7401(
    car: Car,
    controller: str = "none",
    amplitude: Optional[float] = None,
    ramp: float = 0.1,
    t_end: float = 8.0,
) -> dict:
    """ISO 7401 step steer (``controller`` with its defaults through the car's actuator): the
    ``amplitude`` [rad] (default: the steady turn at 4 m/s², or half the car's largest stable
    a_y), and ``metrics`` (response times [s], peak time, overshoot, gains)."""
    return json.loads(
        _native(_skidpad.iso7401, car, controller=controller, amplitude=amplitude, ramp=ramp, t_end=t_end)
    )


def sine_with_dwell(car: Car, controller: str = "none") -> dict:
    """Sine with dwell (FMVSS 126 / UN R140) at 80 km/h: ``benchmark`` (``a``, the handwheel
    angle at 0.3 g [rad], None when the car cannot reach 0.3 g), ``runs`` (each with its
    ratios, lateral displacement, FMVSS verdict ``pass``) and ``pass``."""
    return json.loads(_native(_skidpad.sine_with_dwell, car, controller=controller))


def _sweep_shard(car, steer, vary, indices, samples, seed, metrics_dt, design, threads, options):
    """One shard of a sweep (a Dask task): the CSV lines of the runs ``indices``."""
    _, lines, _ = _native(
        _skidpad.sweep_rows,
        car,
        steer,
        vary,
        indices=list(indices),
        samples=samples,
        seed=seed,
        metrics_dt=metrics_dt,
        design=design,
        threads=threads,
        **options,
    )
    return list(zip(indices, lines))


def sweep(
    car: Car,
    steer: str,
    vary: str,
    *,
    samples: Optional[int] = None,
    seed: int = 1,
    metrics_dt: float = 0.05,
    design: str = "per-car",
    client=None,
    shards: Optional[int] = None,
    threads: Optional[int] = None,
    progress: bool = False,
    csv: Optional[Union[str, os.PathLike]] = None,
    parquet: Optional[Union[str, os.PathLike]] = None,
    **options: Any,
):
    """Many manoeuvres, as ``skidpad sweep``: ``vary`` is ``"name=lo:hi:n,..."`` (a grid) or,
    with ``samples``, ``"name=lo:hi,..."`` (seeded Monte Carlo; names delta, speed, mu, mass,
    yaw_inertia, a_f, a_r, alpha, beta_w); ``options`` as for :func:`simulate` (not ``dt``:
    each run's metrics are sampled every ``metrics_dt``). ``design="nominal"`` designs the
    controller once on ``car``.

    Returns a pandas DataFrame, one row per run in run order, the same rows as the command
    line's CSV. With ``client`` (a ``dask.distributed.Client``) the runs are split into
    ``shards`` (default 4 per worker) that run as Dask tasks on its workers and are gathered in
    run order: the result is identical to the local run. ``threads``: threads per process
    (default: every core locally, 1 in each Dask task so workers do not oversubscribe the
    machine). A local sweep runs in chunks of 256 runs, so Ctrl-C stops it between chunks.
    ``progress=True`` shows Dask's progress bar. ``csv`` writes the CSV text (byte for byte the
    command line's), ``parquet`` a Parquet file (needs pyarrow)."""
    import pandas as pd

    if threads is not None and (not isinstance(threads, int) or threads < 1):
        raise InvalidInputError(f"threads = {threads!r}: expected a positive integer")
    if shards is not None and (not isinstance(shards, int) or shards < 1):
        raise InvalidInputError(f"shards = {shards!r}: expected a positive integer")
    options = _controller_options(options)
    common = dict(samples=samples, seed=seed, metrics_dt=metrics_dt, design=design)
    header, _, n = _native(_skidpad.sweep_rows, car, steer, vary, indices=[], **common, **options)
    if client is None:
        lines = []
        for lo in range(0, n, 256):
            _, part, _ = _native(
                _skidpad.sweep_rows,
                car,
                steer,
                vary,
                indices=list(range(lo, min(lo + 256, n))),
                threads=threads,
                **common,
                **options,
            )
            lines.extend(part)
    else:
        if not hasattr(client, "map") or not hasattr(client, "gather"):
            raise InvalidInputError("client: expected a dask.distributed.Client")
        if shards is None:
            shards = 4 * max(1, len(client.scheduler_info().get("workers", {})))
        shards = max(1, min(int(shards), n)) if n else 1
        parts = [list(range(i, n, shards)) for i in range(shards)]
        futures = client.map(
            _sweep_shard,
            [car] * shards,
            [steer] * shards,
            [vary] * shards,
            parts,
            [samples] * shards,
            [seed] * shards,
            [metrics_dt] * shards,
            [design] * shards,
            [threads or 1] * shards,
            [options] * shards,
            pure=False,
        )
        if progress:
            from distributed import progress as dask_progress

            dask_progress(futures)
        got = [row for part in client.gather(futures) for row in part]
        got.sort(key=lambda x: x[0])
        if [i for i, _ in got] != list(range(n)):
            raise NumericalError("sweep: the gathered shards do not cover every run exactly once")
        lines = [line for _, line in got]
    text = header + "\n" + "".join(line + "\n" for line in lines)
    if csv is not None:
        _write_atomic(os.fspath(csv), text)
    df = pd.read_csv(io.StringIO(text))
    if parquet is not None:
        df.to_parquet(os.fspath(parquet))
    return df


def _write_atomic(path: str, text: str) -> None:
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".skidpad-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
