"""Stability: poles over speed, pole loci, modes and the linear critical speed (docs/model.md
"Track input and stability").

The poles at speed ``v`` are the eigenvalues of ``A(v) = A_0 + A_1 / v`` (docs/model.md
"Wheel-rail forces"),
so every function here evaluates many speeds in one batched eigenvalue solve.

A pole counts as unstable when its real part exceeds ``RTOL * |s|``, and as neutral when
``|Re s|`` is within that band (on the imaginary axis) or ``|s|`` is below an absolute floor
(at the origin). The eigenvalues of A(v) carry rounding errors of order ``eps * ||A||``
amplified by the eigenvalue's condition number, so an undamped mode (a pair on the imaginary
axis) comes out with a real part of either sign at about 1e-12 of its size; a tolerance
relative to the pole's size (a damping ratio of -1e-8, physically zero) keeps such a mode from
being reported as a crossing. A rigid-body mode (the free lateral translation at zero conicity
and no gravitational stiffness) is a double, defective eigenvalue at the origin, which
rounding splits into ``+-sqrt(eps ||A||)``; poles smaller than the floor
``FLOOR * sqrt(eps ||A(v)||_1)`` are taken as such. The root finder works on the growth of the
poles that are not neutral, so a neutral mode neither hides nor slows the refinement of a real
crossing. docs/stability.md has the reasoning and the mode-labelling rule.
"""

import dataclasses
import functools
import math
import warnings

import numpy as np
import pandas as pd
from scipy import optimize

from . import _crossings, _dense, _validate
from ._progress import progress_bar
from .config import defaults
from .model import linear_model
from .vehicle import PARAMETER_GROUPS, PARAMETER_UNITS, parameter_names
from .vehicle_file import load_vehicle

__all__ = ["CriticalSpeed", "PoleLocus", "StabilityMap", "critical_speed",
           "critical_speed_sweep", "damping_ratio", "growth_rate", "hopf_crossings", "is_stable",
           "modes", "pole_locus", "poles", "sensitivity", "solve_parameter", "stability_map"]

#: A pole is unstable when Re(s) > RTOL * |s|: a damping ratio below -RTOL.
RTOL = 1e-8
#: Poles with ``|s| <= FLOOR * sqrt(eps * ||A(v)||_1)`` [1/s] sit at the origin (neutral): ten
#: times the rounding spread of a double eigenvalue there (about 3e-5 1/s for the seed coach at
#: 1 m/s, a time constant of ten hours).
FLOOR = 10.0

#: Thresholds of the mode-labelling rule (docs/stability.md, "The labelling rule").
SWAY_SHARE = 0.2          # carbody lateral and roll each >= this share of the carbody energy
PHASE_SHARE = 0.25        # each bogie >= this share of the bogies' energy: in/out of phase
HUNTING_WHEELSETS = 0.1   # a bogie lateral mode with wheelsets >= this share hunts
HUNTING_MOTION = 0.05     # a wheelset mode with lateral and yaw each >= this share hunts
HUNTING_DAMPING = 0.5     # hunting is oscillatory: damping ratio below this
STRETCH_FLOOR = 1e-6      # a yaw damper's own mode stretches its springs more than rounding

#: Largest number of state matrices eigen-solved in one batched call of :func:`stability_map`.
BATCH = 8192


# -- poles ------------------------------------------------------------------------------------
def poles(vehicle, speeds):
    """Poles of the vehicle at each speed, by batched eigenvalue solves of A(v) = A_0 + A_1/v.

    docs/model.md "Wheel-rail forces" and "Track input and stability": the poles at speed ``v``
    are the eigenvalues of ``A(v)``.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : float or array_like
        Forward speeds [m/s], each > 0.

    Returns
    -------
    ndarray of complex
        Shape ``(len(speeds), n_states)`` (``(n_states,)`` for a scalar speed) [rad/s], each
        row sorted by imaginary part, then real part.

    See Also
    --------
    pole_locus : the same poles, ordered into continuous branches.
    """
    model = linear_model(vehicle)
    values = _dense.eigvals(model.state_matrix(speeds))
    return _sorted(values)


def _sorted(values):
    order = np.lexsort((values.real, values.imag), axis=-1)
    return np.take_along_axis(values, order, axis=-1)


def _floor(a0, a1, speeds):
    """The size below which a pole of ``A = a0 + a1 / v`` sits at the origin [1/s] (FLOOR).

    ``a0``, ``a1`` may be stacks ``(..., n, n)``; the result broadcasts ``a0.shape[:-2]``
    against ``speeds``. The norm is bounded by ``||a0|| + ||a1|| / v`` (no matrix built).
    """
    norm = (np.linalg.norm(a0, 1, axis=(-2, -1))[..., None]
            + np.linalg.norm(a1, 1, axis=(-2, -1))[..., None] / np.atleast_1d(speeds))
    floor = FLOOR * np.sqrt(np.finfo(float).eps * norm)
    return floor.reshape(np.shape(a0)[:-2] + np.shape(speeds))


def _model_floor(model, speeds):
    a0, a1, _ = model.state_matrices
    return _floor(a0, a1, speeds)


def _growth(values, floor):
    """Largest ``Re(s) - RTOL |s|`` over the poles that are not neutral (last axis).

    > 0 means unstable. Neutral poles are left out: those on the imaginary axis
    (``|Re s| <= RTOL |s|``), so that an undamped mode does not put a plateau at ``-RTOL |s|``
    under the root finder, and those at the origin (``|s| <= floor``, a rigid-body mode split
    by rounding). With every pole neutral the growth is ``-floor`` (stable). ``floor`` [1/s]
    broadcasts against ``values.shape[:-1]``.
    """
    floor = np.asarray(floor)
    growth = np.max(_off_axis_growth(values, floor[..., None]), axis=-1)
    return np.where(np.isneginf(growth), -floor, growth)


def _off_axis_growth(values, floor):
    """``Re(s) - RTOL |s|`` of each pole; ``-inf`` for the neutral ones (see :func:`_growth`).

    The floor only decides which poles sit at the origin; it does not shift the test for the
    others, so a crossing is found where ``Re s = RTOL |s|``, a damping ratio of -1e-8.
    """
    size = np.abs(values)
    band = RTOL * size
    neutral = (np.abs(values.real) <= band) | (size <= floor)
    return np.where(neutral, -np.inf, values.real - band)


def _growth_at(model, speeds):
    """The growth (see :func:`_growth`) of a model at one speed or an array of speeds."""
    return _growth(_dense.eigvals(model.state_matrix(speeds)), _model_floor(model, speeds))


def growth_rate(vehicle, speeds):
    """The largest real part of the poles that are not neutral, at each speed [1/s].

    The vehicle is unstable at ``v`` exactly where this is > 0, the test of
    :func:`critical_speed` (a pole within ``RTOL |s|`` of the imaginary axis, or smaller than
    the floor at the origin, is neutral and left out; see the module notes and
    docs/stability.md). ``exp(growth_rate * t)`` is how fast the fastest mode grows (> 0) or
    decays (< 0). One batched eigenvalue solve (docs/model.md, "Track input and stability").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : float or array_like
        Forward speeds [m/s], each > 0.

    Returns
    -------
    float or ndarray
        ``max Re(s)`` over the non-neutral poles [1/s], the shape of ``speeds``; ``-inf``
        where every pole is neutral (no mode grows or decays).

    Examples
    --------
    >>> import railss
    >>> bool(railss.growth_rate("seed", 50.0) < 0 < railss.growth_rate("seed", 70.0))
    True
    """
    model = linear_model(vehicle)
    speeds = _validate.speeds(speeds)
    values = _dense.eigvals(model.state_matrix(speeds))
    neutral = np.isneginf(_off_axis_growth(values, _model_floor(model, speeds)[..., None]))
    rate = np.max(np.where(neutral, -np.inf, values.real), axis=-1)
    return float(rate) if rate.ndim == 0 else rate


def is_stable(vehicle, v):
    """Whether the vehicle is stable at speed ``v``: no non-neutral pole in Re(s) > 0.

    Decided from the poles at ``v`` itself (:func:`growth_rate` <= 0), the test of
    :func:`critical_speed`, so it holds at any speed, inside a searched range or not.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float or array_like
        Forward speed(s) [m/s], each > 0.

    Returns
    -------
    bool or ndarray of bool

    Examples
    --------
    >>> import railss
    >>> railss.is_stable("seed", 50.0), railss.is_stable("seed", 70.0)
    (True, False)
    """
    stable = np.asarray(growth_rate(vehicle, v)) <= 0
    return bool(stable) if stable.ndim == 0 else stable


def damping_ratio(values):
    """The damping ratio ``-Re(s) / |s|`` [-] of poles, as python-control's ``damp``.

    Parameters
    ----------
    values : array_like of complex
        Poles [rad/s].

    Returns
    -------
    ndarray
        One damping ratio per pole, 0 for a pole at the origin.
    """
    values = np.asarray(values)
    size = np.abs(values)
    return np.divide(-values.real, size, out=np.zeros(values.shape), where=size > 0)


# -- mode labels (docs/stability.md) -----------------------------------------------------------
_BODY_GROUPS = {"c": "carbody", "b": "bogies", "w": "wheelsets"}
_MOTIONS = {"y": "lateral", "psi": "yaw", "phi": "roll"}


@functools.lru_cache(maxsize=16)
def _coordinate_index(coordinates):
    """Indices of the coordinates by body group, by motion, and by (group, body, motion)."""
    table = {}
    for i, name in enumerate(coordinates):
        motion, body = name.split("_")
        table.setdefault((_BODY_GROUPS[body[0]], body, _MOTIONS[motion]), []).append(i)
    return table


def _energy_shares(model, vectors):
    """Kinetic-energy share of each coordinate, ``M_ii |s q_i|^2`` normalised (s cancels).

    ``vectors`` are eigenvectors of A (states on axis -2); returns shares on the same axes,
    coordinates on axis -2.
    """
    n = len(model.coordinates)
    energy = np.diag(model.M)[:, None] * np.abs(vectors[..., :n, :]) ** 2
    total = energy.sum(axis=-2, keepdims=True)
    # a yaw damper's own mode can leave the bodies exactly at rest: no shares, not 0/0
    return np.divide(energy, total, out=np.zeros(energy.shape), where=total > 0)


def _label(coordinates, shares, q, pole):
    """The mode label of one eigenvector: the rule of docs/stability.md, "The labelling rule".

    ``shares``: energy share per coordinate; ``q``: the eigenvector's displacement part.
    """
    table = _coordinate_index(coordinates)

    def total(group=None, body=None, motion=None):
        return sum(shares[i].sum() for (g, b, m), i in table.items()
                   if group in (None, g) and body in (None, b) and motion in (None, m))

    groups = {g: total(group=g) for g in _BODY_GROUPS.values()}
    group = max(groups, key=groups.get)
    energy = groups[group]
    motions = {m: total(group=group, motion=m) for m in _MOTIONS.values()}
    motion = max(motions, key=motions.get)
    oscillatory = pole.imag != 0 and damping_ratio(pole) < HUNTING_DAMPING
    suffix = "" if pole.imag != 0 else " (aperiodic)"

    if group == "carbody":
        if (motion != "yaw" and motions["lateral"] >= SWAY_SHARE * energy
                and motions["roll"] >= SWAY_SHARE * energy):
            # Lateral motion at height z above the centre of mass is y - z phi: the roll centre
            # is at z = y / phi, below the centre of mass (lower sway) when y and phi oppose.
            (y,), (phi,) = table[group, "c", "lateral"], table[group, "c", "roll"]
            side = "lower" if (q[y] * np.conj(q[phi])).real < 0 else "upper"
            return f"carbody {side} sway{suffix}"
        return f"carbody {motion}{suffix}"
    if group == "bogies":
        hunting = (motion == "lateral" and oscillatory
                   and groups["wheelsets"] >= HUNTING_WHEELSETS)
        kind = "hunting" if hunting else motion
        bogies = sorted({b for (g, b, _) in table if g == "bogies"})
        if len(bogies) < 2:
            return f"bogie {kind}{suffix}"
        parts = [total(body=b) for b in bogies]
        if min(parts) >= PHASE_SHARE * energy:
            (i1,), (i2,) = table["bogies", "b1", motion], table["bogies", "b2", motion]
            phase = "in phase" if (q[i1] * np.conj(q[i2])).real > 0 else "out of phase"
            return f"bogie {kind}, {phase}{suffix}"
        where = "leading" if parts[0] > parts[1] else "trailing"
        return f"{where} bogie {kind}{suffix}"
    if (oscillatory and motions["lateral"] >= HUNTING_MOTION * energy
            and motions["yaw"] >= HUNTING_MOTION * energy):
        return "wheelset hunting"
    return f"wheelset {motion}{suffix}"


def _internal_label(model, pole, vector):
    """The label of a yaw damper's own mode, or None for a mode of the bodies.

    docs/stability.md, "The labelling rule": a mode belongs to the yaw dampers' internal
    states when the energy in their series springs, ``sum_j K_uu,jj |u_j + (K_qu^T q)_j /
    K_uu,jj|^2 / 2`` (``k_yd |u_j - d_yd theta_j|^2``, docs/model.md), exceeds its kinetic
    energy ``|s|^2 q^H M q / 2`` (and more than the rounding level ``STRETCH_FLOOR`` of ``sum_j
    K_uu,jj |u_j|^2 / 2``): then the damper strokes relax while the bodies move little.
    """
    if not model.internal:
        return None
    n = len(model.coordinates)
    q, u = vector[:n], vector[2 * n:]
    stiffness = np.diag(model.K_uu)
    springs = 0.5 * stiffness * np.abs(u + (model.K_qu.T @ q) / stiffness) ** 2
    kinetic = 0.5 * abs(pole) ** 2 * np.sum(np.diag(model.M) * np.abs(q) ** 2)
    # ... and the springs stretch at all: a rotation at rest (s = 0, u = d theta) has both
    # energies at rounding level
    if springs.sum() <= max(kinetic, STRETCH_FLOOR * np.sum(0.5 * stiffness * np.abs(u) ** 2)):
        return None
    suffix = " (internal state)" if pole.imag != 0 else " (internal state, aperiodic)"
    if len(springs) == 1:
        return f"yaw damper stroke{suffix}"
    if springs.min() >= PHASE_SHARE * springs.sum():
        return f"yaw damper strokes, both bogies{suffix}"
    return f"yaw damper stroke, {'leading' if springs[0] > springs[1] else 'trailing'} " \
           f"bogie{suffix}"


def _label_of(model, values, vectors, k):
    """The label of eigenpair ``k`` of ``(values, vectors)`` from ``np.linalg.eig``."""
    internal = _internal_label(model, values[k], vectors[:, k])
    if internal:
        return internal
    share = _energy_shares(model, vectors[:, [k]])[:, 0]
    return _label(model.coordinates, share, vectors[:len(model.coordinates), k], values[k])


def _mode_rows(model, values, vectors):
    """Label and energy-share summary of each eigenpair (one speed)."""
    shares = _energy_shares(model, vectors)
    table = _coordinate_index(model.coordinates)
    rows = []
    for k, pole in enumerate(values):
        share = shares[:, k]
        groups = {g: sum(share[i].sum() for (gg, _, _), i in table.items() if gg == g)
                  for g in _BODY_GROUPS.values()}
        top = int(np.argmax(share))
        label = (_internal_label(model, pole, vectors[:, k])
                 or _label(model.coordinates, share, vectors[:len(model.coordinates), k], pole))
        rows.append({"pole": pole, "label": label,
                     **{f"share_{g}": float(s) for g, s in groups.items()},
                     "dominant": model.coordinates[top], "dominant_share": float(share[top])})
    return rows


def _eig(model, v):
    """Eigenvalues and eigenvectors of A(v) at a scalar speed [m/s]."""
    return np.linalg.eig(model.state_matrix(v))


def modes(vehicle, v):
    """The modes of the vehicle at one speed: frequency, damping and a label for each pole.

    One row per real pole and per conjugate pair (the pole with ``Im s > 0``), sorted by
    natural frequency. The label says where the eigenvector puts the kinetic energy
    ``M_ii |s q_i|^2``, or, for a yaw damper stroke's own mode, that it is one (docs/stability.md,
    "The labelling rule"); docs/model.md "Mass" and "Track input and stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0.

    Returns
    -------
    pandas.DataFrame
        Columns ``pole`` (complex) [rad/s]; ``frequency_hz``, the natural frequency ``|s|/2pi``
        [Hz]; ``damped_frequency_hz``, ``Im(s)/2pi`` [Hz]; ``damping_ratio`` ``-Re(s)/|s|``
        [-]; ``label``; ``share_carbody``, ``share_bogies``, ``share_wheelsets``, the kinetic
        energy shares of the bodies [-]; ``dominant``, the coordinate with the largest share,
        and ``dominant_share`` [-]. ``attrs`` holds ``vehicle`` and ``speed``.

    Examples
    --------
    >>> import railss
    >>> table = railss.modes("seed", 61.0)
    >>> table.loc[table.damping_ratio.idxmin(), "label"]
    'bogie hunting, in phase'
    """
    vehicle = load_vehicle(vehicle)
    model = linear_model(vehicle)
    speed = _scalar_speed(v)
    values, vectors = _eig(model, speed)
    keep = np.flatnonzero(values.imag >= 0)
    table = pd.DataFrame(_mode_rows(model, values[keep], vectors[:, keep]))
    s = table["pole"].to_numpy()
    table.insert(1, "frequency_hz", np.abs(s) / (2 * np.pi))
    table.insert(2, "damped_frequency_hz", s.imag / (2 * np.pi))
    table.insert(3, "damping_ratio", damping_ratio(s))
    table = table.sort_values(["frequency_hz", "damping_ratio"], ignore_index=True)
    table.attrs.update(vehicle=vehicle.name, speed=speed)
    return table


def _scalar_speed(v):
    return _validate.speed(v)


# -- pole locus -------------------------------------------------------------------------------
def _track(values, vectors):
    """Order the eigenpairs of each speed into branches by the overlap of their eigenvectors.

    ``values`` ``(n_speeds, n)``, ``vectors`` ``(n_speeds, n, n)`` (unit columns, as
    ``numpy.linalg.eig`` returns them). At each speed the eigenpairs are assigned to the
    branches (``scipy.optimize.linear_sum_assignment``) to maximise ``|u_prev^H u|``, the
    overlap with each branch's eigenvector at the previous speed: a pole keeps its mode shape
    from speed to speed even where two branches pass close in the complex plane, where their
    positions alone cannot tell them apart. A conjugate pair has conjugate, often nearly equal
    (up to phase) eigenvectors, so a pole is never assigned across the real axis.
    Returns the reordered ``(values, vectors)``.
    """
    values, vectors = values.copy(), vectors.copy()
    for k in range(1, len(values)):
        overlap = np.abs(vectors[k - 1].conj().T @ vectors[k])
        opposite = values[k - 1].imag[:, None] * values[k].imag[None, :] < 0
        _, cols = optimize.linear_sum_assignment(1.0 - overlap + 2.0 * opposite)
        values[k], vectors[k] = values[k, cols], vectors[k][:, cols]
    return values, vectors


@dataclasses.dataclass(frozen=True, eq=False)
class PoleLocus:
    """The poles of a vehicle over speed, ordered into continuous branches (:func:`pole_locus`).

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    speeds : ndarray
        Increasing forward speeds [m/s], shape ``(n_speeds,)``.
    poles : ndarray of complex
        ``poles[k, b]`` is branch ``b`` at ``speeds[k]`` [rad/s], shape
        ``(n_speeds, n_branches)``; conjugate branches are separate branches.
    labels : tuple of str
        The mode label of each branch (docs/stability.md): its label at the first speed where
        it is unstable, else where it is least damped.
    critical : CriticalSpeed
        :func:`critical_speed` over the locus's speed range.
    """

    vehicle: str
    speeds: np.ndarray
    poles: np.ndarray
    labels: tuple
    critical: "CriticalSpeed"

    @property
    def damping_ratio(self):
        """Damping ratio ``-Re(s)/|s|`` of every pole [-], shape of :attr:`poles`."""
        return damping_ratio(self.poles)

    @property
    def frequency_hz(self):
        """Natural frequency ``|s|/2pi`` of every pole [Hz], shape of :attr:`poles`."""
        return np.abs(self.poles) / (2 * np.pi)

    @property
    def damped_frequency_hz(self):
        """Damped frequency ``|Im s|/2pi`` of every pole [Hz], shape of :attr:`poles`."""
        return np.abs(self.poles.imag) / (2 * np.pi)

    def to_pole_zero_data(self):
        """The locus as ``control.PoleZeroData``: speeds as gains, branches as loci.

        The poles marked are those at the lowest speed; there are no zeros (the vehicle has
        many inputs and outputs). python-control's own re-sorting of loci is turned off, the
        branches are already continuous.
        """
        import control

        return control.PoleZeroData(self.poles[0], np.array([], dtype=complex),
                                    gains=self.speeds, loci=self.poles,
                                    sysname=f"{self.vehicle} over speed", sort_loci=False)

    def to_frame(self):
        """The locus as a long DataFrame: one row per (speed, branch)."""
        n_speeds, n_branches = self.poles.shape
        return pd.DataFrame({
            "speed": np.repeat(self.speeds, n_branches),
            "branch": np.tile(np.arange(n_branches), n_speeds),
            "label": np.tile(np.array(self.labels, dtype=object), n_speeds),
            "pole": self.poles.ravel(),
            "frequency_hz": self.frequency_hz.ravel(),
            "damping_ratio": self.damping_ratio.ravel()})

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.pole_locus_plot`; returns its Figure."""
        from .stability_plot import pole_locus_plot

        return pole_locus_plot(self, **kwargs)


def pole_locus(vehicle, speeds, tol=1e-3):
    """The root locus versus speed: every pole followed from speed to speed as one branch.

    Eigenpairs are computed in one batched solve and matched between neighbouring speeds by
    the overlap of their eigenvectors (an assignment, ``scipy.optimize.linear_sum_assignment``),
    not by position, so that a branch is one physical mode and labels do not swap where two
    branches pass close (docs/stability.md, "Poles over speed"). docs/model.md "Track input and
    stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : array_like
        At least two strictly increasing forward speeds [m/s], each > 0. The finer the grid,
        the surer the matching where mode shapes change fast.
    tol : float
        Tolerance of the critical speed stored in the locus [m/s].

    Returns
    -------
    PoleLocus

    Examples
    --------
    >>> import numpy as np, railss
    >>> locus = railss.pole_locus("seed", np.linspace(5, 120, 231))
    >>> locus.poles.shape
    (231, 34)
    """
    vehicle = load_vehicle(vehicle)
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or len(speeds) < 2 or np.any(np.diff(speeds) <= 0):
        raise ValueError("speeds must be at least two strictly increasing speeds [m/s], got "
                         f"{np.array2string(speeds, threshold=6)}")
    model = linear_model(vehicle)
    with _dense.single_threaded_blas():
        values, vectors = np.linalg.eig(model.state_matrix(speeds))
    branches, vectors = _track(values, vectors)

    # Where each branch is labelled: first unstable speed, else least damped speed.
    unstable = _growth(branches[..., None], _model_floor(model, speeds)[:, None]) > 0
    at = np.where(unstable.any(axis=0), unstable.argmax(axis=0),
                  damping_ratio(branches).argmin(axis=0))
    labels = tuple(_label_of(model, branches[k], vectors[k], b) for b, k in enumerate(at))
    critical = critical_speed(vehicle, v_min=float(speeds[0]), v_max=float(speeds[-1]), tol=tol)
    return PoleLocus(vehicle.name, speeds, branches, labels, critical)


# -- crossings of the imaginary axis (docs/stability.md, "Exact crossings") -------------------
# The method's defaults live in railss.config ("critical_speed.method", ".exact_max_states",
# ".n_grid"). The exact method's bialternate eigenproblem has order n(n-1)/2; measured on a
# busy 2-core machine: 0.11 s at 34 states, 0.17 s at 38, 0.2 s at 40, 0.5 s at 50 and 1.1 s
# at 60, against about 0.02 s for the grid method. With Newton's method on the crossing pole
# the grid method takes 8 + 3 eigenvalue solves to 1e-6 m/s for the seed coach; an
# instability interval narrower than its grid step can be missed: it is a search.
#: A pole at a candidate crossing must be this close to the axis (``|Re s| <= SCREEN |s|``,
#: or ``|s| <= SCREEN ||A||`` for a real one) before Newton's method refines it.
SCREEN = 1e-6
#: Newton steps at most, per crossing (it converges quadratically: 1-3 from a candidate).
NEWTON_STEPS = 8
#: A crossing is transversal when ``|Re ds/dv| v >= TRANSVERSAL ||A(v)||`` (a pole of a mode
#: that does not depend on speed has ``ds/dv = 0`` up to rounding).
TRANSVERSAL = 1e-10


def _norm_scale(model, v):
    """``||A_0||_1 + ||A_1||_1 / v``, the bound on ``||A(v)||_1`` the floor uses."""
    a0, a1, _ = model.state_matrices
    return float(np.linalg.norm(a0, 1) + np.linalg.norm(a1, 1) / v)


def _newton(a0, a1, v, pick, scale, steps=NEWTON_STEPS, xtol=None):
    """Newton's method on ``Re s(v) = 0`` for one pole of ``A(v) = a0 + a1 / v``.

    ``ds/dv = -(w^H A_1 u) / (v^2 w^H u)`` (:func:`railss._crossings.eig_with_derivative`).
    ``pick(values, derivatives)`` chooses the pole at the first speed (an index, or None: no
    such pole); after that the pole followed is the one nearest its predicted position. Stops
    when the step is below ``xtol`` [m/s] (default ``1e-10 v``). Returns ``((v, s, ds/dv, u),
    n_solves)``, or ``(None, n_solves)`` when no transversal pole converges.
    """
    predicted = None
    for solves in range(1, steps + 1):
        values, vectors, derivative = _crossings.eig_with_derivative(a0, a1, v)
        if predicted is None:
            k = pick(values, derivative)
            if k is None:
                return None, solves
        else:
            k = int(np.argmin(np.abs(values - predicted)))
        s, ds = values[k], derivative[k]
        if not _transversal(ds, v, scale(v)):
            return None, solves
        step = -s.real / ds.real
        if abs(step) <= (xtol if xtol is not None else 1e-10 * v):
            return (v + step, s, ds, vectors[:, k]), solves
        if not (0 < v + step < 2 * v):
            return None, solves
        predicted = s + ds * step
        v = v + step
    return None, steps


def _transversal(derivative, v, scale):
    """The poles whose real part moves with speed: ``|Re ds/dv| v >= TRANSVERSAL ||A(v)||``."""
    rate = np.abs(derivative.real) * v
    return np.isfinite(rate) & (rate >= TRANSVERSAL * scale)


def _hopf_pick(floor, v, scale):
    """Chooses the pole with Im s > 0 nearest the axis among those that move with speed, if
    within SCREEN (see :func:`_newton`): an undamped speed-independent mode is on the axis
    everywhere and must not be taken for the crossing one.
    """
    def pick(values, derivative):
        ratio = np.abs(values.real) / np.abs(values)
        ok = ((values.imag > 0) & (np.abs(values) > floor) & (ratio <= SCREEN)
              & _transversal(derivative, v, scale))
        return int(np.argmin(np.where(ok, ratio, np.inf))) if ok.any() else None
    return pick


def _real_pick(v, scale):
    """Chooses the real pole nearest zero among those that move with speed, if within
    SCREEN ||A|| (see :func:`_newton`).
    """
    def pick(values, derivative):
        ok = ((values.imag == 0) & (np.abs(values) <= SCREEN * scale)
              & _transversal(derivative, v, scale))
        return int(np.argmin(np.where(ok, np.abs(values), np.inf))) if ok.any() else None
    return pick


def _exact_crossings(model, v_min, v_max):
    """Every crossing of the imaginary axis in ``[v_min, v_max]`` [m/s], verified.

    Returns the table rows (sorted by speed) and the number of eigenvalue problems solved.
    """
    a0, a1, _ = model.state_matrices
    norm0, norm1 = np.linalg.norm(a0, 1), np.linalg.norm(a1, 1)

    def floor(mu):  # the origin floor of _floor, as a function of mu = 1/v
        return FLOOR * np.sqrt(np.finfo(float).eps * (norm0 + norm1 * mu))

    def scale(v):
        return norm0 + norm1 / v

    mu_lo, mu_hi = 1.0 / v_max, 1.0 / v_min
    found = []
    with _dense.single_threaded_blas():
        pencil = _crossings.reduce(a0, a1, math.sqrt(mu_lo * mu_hi))
        hopf, real = _crossings.candidates(pencil, mu_lo, mu_hi, floor)
        n_solves = 4  # two probes of the pencils' structure, the two pencils
        for kind, mus in (("hopf", hopf), ("real", real)):
            for mu in mus:
                v = 1.0 / mu
                pick = (_hopf_pick(floor(mu), v, scale(v)) if kind == "hopf"
                        else _real_pick(v, scale(v)))
                hit, solves = _newton(pencil.a0, pencil.a1, v, pick, scale)
                n_solves += solves
                if hit is None:
                    continue
                speed, s, ds, _ = hit
                if not v_min <= speed <= v_max:
                    continue
                if any(abs(speed - other[1]) <= 1e-9 * speed and abs(s - other[2])
                       <= 1e-6 * max(abs(s), 1.0) for other in found):
                    continue  # the same crossing from two candidates
                found.append((kind, speed, s if s.imag >= 0 else np.conj(s), ds))
        found.sort(key=lambda row: row[1])
        # The label, and the verification, from an ordinary eigenvalue solve of the full A(v).
        rows = []
        if found:
            speeds = np.array([row[1] for row in found])
            values, vectors = np.linalg.eig(model.state_matrix(speeds))
            n_solves += len(found)
        for i, (kind, speed, s, ds) in enumerate(found):
            k = int(np.argmin(np.abs(values[i] - s)))
            pole = values[i, k]
            rows.append({"speed": float(speed),
                         "frequency": float(abs(pole.imag) / (2 * math.pi)),
                         "direction": 1 if ds.real > 0 else -1,
                         "mode": _label_of(model, values[i], vectors[i], k),
                         "kind": kind, "pole": complex(pole), "rate": float(ds.real)})
    return rows, n_solves


_CROSSING_COLUMNS = ["speed", "frequency", "direction", "mode", "kind", "pole", "rate"]


def _crossing_table(rows, vehicle, v_min, v_max, method, n_solves):
    table = pd.DataFrame(rows, columns=_CROSSING_COLUMNS).astype(
        {"speed": float, "frequency": float, "direction": int, "rate": float})
    table.attrs.update(vehicle=vehicle, v_min=float(v_min), v_max=float(v_max), method=method,
                       n_solves=n_solves)
    return table


def hopf_crossings(vehicle, v_min=1.0, v_max=150.0):
    """Every speed in a range at which a pole crosses the imaginary axis, found exactly.

    ``A(v) = A_0 + A_1 / v`` (docs/model.md "Wheel-rail forces") is affine in ``mu = 1/v``. A pole
    pair sits
    on the imaginary axis, ``s = +-i w``, exactly where two eigenvalues sum to zero, i.e. where
    the bialternate product ``2A(mu) (.) I = B_0 + mu B_1`` (order ``n(n-1)/2``, eigenvalues
    ``lambda_i + lambda_j``) is singular: all such speeds are the real eigenvalues ``mu`` of
    that one pencil (Guckenheimer, Myers and Sturmfels, "Computing Hopf bifurcations I", SIAM
    J. Numer. Anal. 34 (1997) 1-21; Govaerts, "Numerical Methods for Bifurcations of Dynamical
    Equilibria", SIAM 2000). A real pole passes zero where ``det A(mu) = 0``, the ``n x n``
    pencil ``(A_0, -A_1)``. Eigenvalues outside the range, infinite ones, neutral saddles (real
    pairs ``+-lambda``) and speed-independent modes (an undamped mode, a rigid-body zero) do not
    become crossings: each candidate is refined by Newton's method on ``Re s(v) = 0`` and kept
    only when a simple pole crosses transversally; its mode comes from an ordinary eigenvalue
    solve of ``A(v)`` at that speed. docs/stability.md, "Exact crossings".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v_min, v_max : float
        Speed range [m/s], ``0 < v_min < v_max``.

    Returns
    -------
    pandas.DataFrame
        One row per crossing, by speed: ``speed`` [m/s]; ``frequency`` ``|Im s| / 2 pi`` [Hz]
        (0 for a real pole); ``direction`` +1 into the right half-plane as the speed rises, -1
        out of it (the sign of ``Re ds/dv``); ``mode``, the label (docs/stability.md);
        ``kind`` ``"hopf"`` (a pair: the unstable count changes by 2) or ``"real"`` (by 1);
        ``pole`` ``s`` at that speed (``Im s >= 0``) [rad/s]; ``rate`` ``Re ds/dv`` [1/s per
        m/s]. ``attrs`` holds ``vehicle``, ``v_min``, ``v_max``, ``method`` and ``n_solves``.

    Examples
    --------
    >>> import railss
    >>> table = railss.hopf_crossings("seed", 1.0, 150.0)
    >>> table.speed.round(2).tolist(), table.direction.tolist()
    ([60.99, 67.62, 145.57], [1, 1, 1])
    """
    v_min, v_max = _validate.speed_range(v_min, v_max)
    vehicle = load_vehicle(vehicle)
    rows, n_solves = _exact_crossings(linear_model(vehicle), float(v_min), float(v_max))
    return _crossing_table(rows, vehicle.name, v_min, v_max, "exact", n_solves)


# -- critical speed ---------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class CriticalSpeed:
    """The outcome of :func:`critical_speed`.

    Attributes
    ----------
    status : {"critical", "stable", "unstable"}
        ``"critical"``: a pole crosses into the right half-plane within the range;
        ``"stable"``: none does up to ``v_max``; ``"unstable"``: already unstable at ``v_min``.
    speed : float or None
        The lowest crossing speed [m/s]; None unless status is ``"critical"``.
    frequency : float or None
        Frequency ``|Im s|/2pi`` of the crossing pole at that speed [Hz].
    wavelength : float or None
        ``speed / frequency`` [m], the wavelength of the hunting motion along the track.
    intervals : tuple of (float, float)
        Every speed interval of instability found in the range [m/s].
    v_min, v_max : float
        The range searched [m/s].
    tol : float
        Tolerance of the crossing speeds [m/s] (the exact method refines them further).
    n_solves : int
        Number of eigenvalue problems solved.
    mode : str or None
        Label of the crossing mode (docs/stability.md); for ``"unstable"``, of the most
        unstable mode at ``v_min``; None for ``"stable"``.
    method : {"exact", "grid"}
        ``"exact"``: every crossing in the range was found (:func:`hopf_crossings`), so the
        intervals are complete; ``"grid"``: a search on a grid of speeds, which can miss an
        interval narrower than its step.
    crossings : pandas.DataFrame or None
        The crossings the intervals were built from, as :func:`hopf_crossings` returns them
        (for the grid method: the sign changes it found and refined).
    """

    status: str
    speed: float | None
    frequency: float | None
    wavelength: float | None
    intervals: tuple
    v_min: float
    v_max: float
    tol: float
    n_solves: int
    mode: str | None = None
    method: str = "grid"
    crossings: pd.DataFrame | None = dataclasses.field(default=None, compare=False, repr=False)

    def to_dict(self):
        """A JSON-ready dict of the result (the crossings as a list of records)."""
        out = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        out["intervals"] = [list(interval) for interval in self.intervals]
        if self.crossings is not None:
            table = self.crossings.drop(columns="pole")
            out["crossings"] = table.to_dict(orient="records")
        return out

    def __str__(self):
        """The result in words, as ``railss critical-speed`` prints it."""
        whole_range = len(self.intervals) == 1 and self.intervals[0][1] >= self.v_max
        spans = "  unstable between (m/s): " + ", ".join(
            f"{start:.1f}-{end:.1f}" for start, end in self.intervals)
        if self.method == "exact":
            how = "  (exact: every crossing of the imaginary axis in the range)"
        else:
            step = (self.v_max - self.v_min) / max(self.n_grid - 1, 1)
            how = (f"  (grid search, step {step:.3g} m/s: an interval of instability narrower "
                   f"than that can be missed)")
        if self.status == "stable":
            return (f"stable over the whole range {self.v_min:g}-{self.v_max:g} m/s (no pole "
                    f"crosses into the right half-plane)\n{how}")
        if self.status == "critical":
            lines = [f"linear critical speed {self.speed:.1f} m/s ({self.speed * 3.6:.1f} km/h)",
                     f"  crossing pole: {self.frequency:.3f} Hz, wavelength "
                     f"{self.wavelength:.2f} m",
                     f"  unstable mode: {self.mode}"]
        else:
            lines = [f"UNSTABLE already at the lowest speed searched, {self.v_min:g} m/s: no "
                     f"crossing in {self.v_min:g}-{self.v_max:g} m/s; a critical speed, if "
                     f"there is one, lies below {self.v_min:g} m/s",
                     f"  most unstable mode there: {self.mode}"]
        return "\n".join((lines if whole_range else lines + [spans]) + [how])

    @property
    def n_grid(self):
        """Number of grid speeds of a grid search (``attrs`` of :attr:`crossings`)."""
        return int(self.crossings.attrs.get("n_grid", 0)) if self.crossings is not None else 0


def _method(method, model):
    method = defaults["critical_speed.method"] if method is None else method
    if method not in ("auto", "exact", "grid"):
        raise ValueError(f"method must be 'exact', 'grid' or 'auto', got {method!r}")
    if method == "auto":
        largest = defaults["critical_speed.exact_max_states"]
        return "exact" if model.state_matrices[0].shape[0] <= largest else "grid"
    return method


def _unstable_count(model, speeds):
    """Number of unstable poles (not neutral, ``Re s > RTOL |s|``) at each speed."""
    values = _dense.eigvals(model.state_matrix(speeds))
    growth = _off_axis_growth(values, _model_floor(model, speeds)[..., None])
    return np.sum(growth > 0, axis=-1)


def critical_speed(vehicle, v_min=None, v_max=None, tol=None, n_grid=None, method=None):
    """The linear critical speed: the lowest speed at which a pole crosses into Re(s) > 0.

    Two methods (docs/stability.md, "Critical speed"; docs/model.md "Track input and stability"):

    - ``"exact"``: every crossing of the imaginary axis in the range (:func:`hopf_crossings`),
      then the number of unstable poles between them, so the intervals of instability are
      complete whatever the range; the crossings' directions must account for every change of
      that number (else a RuntimeWarning).
    - ``"grid"``: the growth ``max Re(s) - RTOL |s|`` over the poles that are not neutral on
      ``n_grid`` speeds (one batched solve), every sign change refined by Newton's method on
      the crossing pole's ``Re s(v)`` with the analytic derivative ``ds/dv = -(w^H A_1 u) /
      (v^2 w^H u)``, safeguarded by bisection. A search: an interval of instability narrower
      than the grid step can be missed. Fast: for parameter studies.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v_min, v_max : float, optional
        Speed range searched [m/s], ``0 < v_min < v_max`` (default
        ``railss.defaults["critical_speed.v_min"]``, ``["critical_speed.v_max"]``: 1 and
        150 m/s).
    tol : float, optional
        Absolute tolerance of the crossing speeds [m/s] (default ``["critical_speed.tol"]``,
        1e-3 m/s).
    n_grid : int, optional
        Number of grid speeds of the grid method (default ``["critical_speed.n_grid"]``, 8).
    method : {"exact", "grid", "auto"}, optional
        Default ``["critical_speed.method"]``, ``"auto"``: exact for vehicles of at most
        ``["critical_speed.exact_max_states"]`` (40) states, else the grid.

    Returns
    -------
    CriticalSpeed
        ``status`` is ``"stable"`` (not an error) when no pole crosses in the range.

    Examples
    --------
    >>> import railss
    >>> result = railss.critical_speed("seed")
    >>> round(result.speed, 1), result.mode, result.method
    (61.0, 'bogie hunting, in phase', 'exact')
    """
    v_min = defaults["critical_speed.v_min"] if v_min is None else v_min
    v_max = defaults["critical_speed.v_max"] if v_max is None else v_max
    tol = defaults["critical_speed.tol"] if tol is None else tol
    n_grid = defaults["critical_speed.n_grid"] if n_grid is None else n_grid
    v_min, v_max = _validate.speed_range(v_min, v_max)
    tol = _validate.number(tol, "tol", "m/s", positive=True)
    n_grid = _validate.count(n_grid, "n_grid", minimum=2)
    vehicle = load_vehicle(vehicle)
    model = linear_model(vehicle)
    v_min, v_max = float(v_min), float(v_max)
    if _method(method, model) == "exact":
        return _critical_exact(vehicle, model, v_min, v_max, tol)
    return _critical_grid(vehicle, model, v_min, v_max, tol, int(n_grid))


def _critical_exact(vehicle, model, v_min, v_max, tol):
    rows, n_solves = _exact_crossings(model, v_min, v_max)
    speeds = [row["speed"] for row in rows]
    # One speed inside each stretch between crossings (the ends of the range for the first
    # and the last): its count of unstable poles says whether the stretch is unstable.
    probes = np.array([v_min] + [0.5 * (a + b) for a, b in zip(speeds, speeds[1:])] + [v_max])
    counts = _unstable_count(model, probes)
    n_solves += len(probes)
    change = [(2 if row["kind"] == "hopf" else 1) * row["direction"] for row in rows]
    if not rows:  # one stretch, probed at both ends
        change, counts = [0], counts
    if not np.array_equal(np.diff(counts), change):
        warnings.warn(
            f"{vehicle.name}: the unstable pole counts between the crossings "
            f"({counts.tolist()}) do not follow from their directions ({change}) in "
            f"{v_min:g}-{v_max:g} m/s: a crossing may be missing", RuntimeWarning, stacklevel=3)
    edges = [v_min] + speeds + [v_max]
    unstable = counts[: len(edges) - 1] > 0
    intervals = []
    for k in np.flatnonzero(unstable):
        start, end = edges[k], edges[k + 1]
        if intervals and intervals[-1][1] == start:
            intervals[-1] = (intervals[-1][0], end)
        else:
            intervals.append((start, end))
    table = _crossing_table(rows, vehicle.name, v_min, v_max, "exact", n_solves)
    common = dict(intervals=tuple(intervals), v_min=v_min, v_max=v_max, tol=tol,
                  method="exact", crossings=table)
    first = rows[speeds.index(intervals[0][0])] if intervals and not unstable[0] else None
    return _result(model, bool(unstable[0]), first, n_solves, **common)


def _result(model, unstable_at_min, first, n_solves, **common):
    """The CriticalSpeed: ``"unstable"`` (labelled by the most unstable mode at ``v_min``),
    else ``"critical"`` at ``first``, the row of the first crossing into the right
    half-plane, else (``first`` None) ``"stable"``.
    """
    if unstable_at_min:
        v_min = common["v_min"]
        values, vectors = _eig(model, v_min)
        k = int(np.argmax(_off_axis_growth(values, _model_floor(model, v_min))))
        return CriticalSpeed("unstable", None, None, None, n_solves=n_solves + 1,
                             mode=_label_of(model, values, vectors, k), **common)
    if first is None:
        return CriticalSpeed("stable", None, None, None, n_solves=n_solves, **common)
    frequency = first["frequency"]
    wavelength = first["speed"] / frequency if frequency > 0 else math.inf
    return CriticalSpeed("critical", first["speed"], frequency, float(wavelength),
                         n_solves=n_solves, mode=first["mode"], **common)


def _refine_edge(model, lo, hi, growth_lo, growth_hi, tol):
    """Newton's method on the crossing pole's ``Re s(v)`` between grid speeds ``lo < hi`` whose
    growth changes sign, safeguarded by bisection on the growth. Returns ``(speed, pole, ds/dv,
    label, n_solves)``.
    """
    a0, a1, _ = model.state_matrices
    up = growth_hi > 0  # unstable at hi: a crossing into the right half-plane
    v = lo - growth_lo * (hi - lo) / (growth_hi - growth_lo)  # regula falsi start
    predicted, solves = None, 0
    while True:
        solves += 1
        values, vectors, derivative = _crossings.eig_with_derivative(a0, a1, v)
        growth = _off_axis_growth(values, _model_floor(model, v))
        if (np.max(growth) > 0) == up:
            hi = v
        else:
            lo = v
        if predicted is None:
            k = int(np.argmax(growth))  # the pole of largest growth: the one crossing
        else:
            k = int(np.argmin(np.abs(values - predicted)))
        s, ds = values[k], derivative[k]
        step = -s.real / ds.real if np.isfinite(ds.real) and ds.real != 0 else math.inf
        if abs(step) <= tol or hi - lo <= tol or solves >= 60:
            speed = v + step if abs(step) <= tol else 0.5 * (lo + hi)
            return speed, s, ds, _label_of(model, values, vectors, k), solves
        if lo < v + step < hi:
            predicted, v = s + ds * step, v + step
        else:  # Newton left the bracket: bisect, and pick the pole afresh
            predicted, v = None, 0.5 * (lo + hi)


def _critical_grid(vehicle, model, v_min, v_max, tol, n_grid):
    grid = np.linspace(v_min, v_max, n_grid)
    growth = _growth_at(model, grid)
    n_solves = len(grid)
    unstable = growth > 0
    rows = []
    for k in np.flatnonzero(unstable[1:] != unstable[:-1]):
        speed, s, ds, label, solves = _refine_edge(model, grid[k], grid[k + 1], growth[k],
                                                   growth[k + 1], tol)
        n_solves += solves
        rows.append({"speed": float(speed), "frequency": float(abs(s.imag) / (2 * math.pi)),
                     "direction": 1 if unstable[k + 1] else -1, "mode": label,
                     "kind": "hopf" if s.imag != 0 else "real",
                     "pole": complex(s if s.imag >= 0 else np.conj(s)),
                     "rate": float(ds.real)})
    edges = [row["speed"] for row in rows]
    # Pair the edges into instability intervals; the range ends close open ones.
    bounds = ([v_min] if unstable[0] else []) + edges + ([v_max] if unstable[-1] else [])
    intervals = tuple(zip(bounds[::2], bounds[1::2]))
    table = _crossing_table(rows, vehicle.name, v_min, v_max, "grid", n_solves)
    table.attrs["n_grid"] = n_grid
    common = dict(intervals=intervals, v_min=v_min, v_max=v_max, tol=tol, method="grid",
                  crossings=table)
    return _result(model, bool(unstable[0]), rows[0] if rows else None, n_solves, **common)


_critical = critical_speed


# -- parameters -------------------------------------------------------------------------------
_DESCRIPTIONS = {k: text for group in PARAMETER_GROUPS.values() for k, (_, text) in group.items()}

def _with(vehicle, names, value):
    return vehicle.replace(**dict.fromkeys(names, float(value)))


def _describe(names):
    """``name`` or ``name1=name2``, its unit and meaning, for messages and plot labels."""
    return "=".join(names), PARAMETER_UNITS[names[0]], _DESCRIPTIONS[names[0]]


def critical_speed_sweep(vehicle, parameter, values, progress=False, **kwargs):
    """The critical speed for each value of one numeric parameter (the seed paper's section 5).

    Each value is a :func:`critical_speed` call of its own, so the sweep agrees with it point
    by point. docs/model.md "Track input and stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    parameter : str or tuple of str
        Numeric parameter name (e.g. ``"gamma"``, the effective conicity [-]); several names are
        all set to the same value (e.g. ``("k_px", "k_py")``).
    values : array_like of float
        The parameter values, in the parameter's unit (:data:`railss.vehicle.PARAMETER_UNITS`).
    progress : bool or None
        A progress bar on stderr: True always, False (default) never, None only on a
        terminal.
    **kwargs
        Passed to :func:`critical_speed` (``v_min``, ``v_max`` [m/s], ``tol`` [m/s], ``n_grid``,
        ``method``: ``"grid"`` for speed over many values).

    Returns
    -------
    pandas.DataFrame
        Columns ``value``; ``critical_speed`` [m/s] and ``frequency`` [Hz] and ``wavelength``
        [m] (NaN unless the status is ``"critical"``); ``mode``; ``status``. ``attrs`` holds
        ``parameter``, ``unit``, ``description``, ``vehicle``, ``v_min`` and ``v_max`` [m/s].

    Examples
    --------
    >>> import railss
    >>> sweep = railss.critical_speed_sweep("seed", "gamma", [0.02, 0.04, 0.1])
    >>> sweep.critical_speed.round(1).tolist()
    [88.9, 61.0, 37.7]
    """
    vehicle = load_vehicle(vehicle)
    names = parameter_names(parameter)
    values = np.atleast_1d(np.asarray(values, dtype=float))
    rows, result = [], None
    for value in progress_bar(values, desc=f"critical speed over {'='.join(names)}",
                              progress=progress):
        result = critical_speed(_with(vehicle, names, value), **kwargs)
        missing = result.status != "critical"
        rows.append({"value": float(value),
                     "critical_speed": math.nan if missing else result.speed,
                     "frequency": math.nan if missing else result.frequency,
                     "wavelength": math.nan if missing else result.wavelength,
                     "mode": result.mode, "status": result.status})
    table = pd.DataFrame(rows, columns=["value", "critical_speed", "frequency", "wavelength",
                                        "mode", "status"])
    name, unit, description = _describe(names)
    table.attrs.update(parameter=name, unit=unit, description=description, vehicle=vehicle.name)
    if result is not None:
        table.attrs.update(v_min=result.v_min, v_max=result.v_max)
    return table


@dataclasses.dataclass(frozen=True, eq=False)
class StabilityMap:
    """Stability over a (parameter value x speed) grid (:func:`stability_map`).

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    parameter : str
        The parameter name (``"k_px=k_py"`` for several set together).
    unit : str
        Its unit.
    description : str
        What it is (:data:`railss.vehicle.PARAMETER_GROUPS`).
    values : ndarray
        Parameter values, shape ``(n_values,)``.
    speeds : ndarray
        Forward speeds [m/s], shape ``(n_speeds,)``.
    max_real : ndarray
        Largest real part of the poles [1/s], shape ``(n_values, n_speeds)``.
    min_damping : ndarray
        Least damping ratio ``-Re(s)/|s|`` of the poles [-], same shape.
    growth : ndarray
        Largest ``Re(s) - RTOL |s|`` of the poles that are not neutral [1/s], same
        shape: > 0 unstable, the test :func:`critical_speed` uses. Its zero level is the
        stability boundary.
    """

    vehicle: str
    parameter: str
    unit: str
    description: str
    values: np.ndarray
    speeds: np.ndarray
    max_real: np.ndarray
    min_damping: np.ndarray
    growth: np.ndarray

    @property
    def unstable(self):
        """Boolean grid: True where a pole is in the right half-plane."""
        return self.growth > 0

    def to_frame(self):
        """A long DataFrame: one row per (value, speed)."""
        value, speed = np.meshgrid(self.values, self.speeds, indexing="ij")
        return pd.DataFrame({"value": value.ravel(), "speed": speed.ravel(),
                             "max_real": self.max_real.ravel(),
                             "min_damping": self.min_damping.ravel(),
                             "unstable": self.unstable.ravel()})

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.stability_map_plot`; returns its Figure."""
        from .stability_plot import stability_map_plot

        return stability_map_plot(self, **kwargs)


def stability_map(vehicle, speeds, parameter, values):
    """Largest real part and least damping ratio over a grid of parameter values and speeds.

    One linear model per value; then every ``A = A_0 + A_1 / v`` of the grid is built by
    broadcasting and eigen-solved in batched calls of at most :data:`BATCH` matrices (one call
    for grids up to that size; the limit bounds the memory). docs/model.md "Wheel-rail forces" and
    "Track input and stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : array_like of float
        Forward speeds [m/s], each > 0.
    parameter : str or tuple of str
        Numeric parameter name, e.g. ``"gamma"`` [-]; several names are set together.
    values : array_like of float
        Parameter values, in the parameter's unit.

    Returns
    -------
    StabilityMap

    Examples
    --------
    >>> import numpy as np, railss
    >>> smap = railss.stability_map("seed", np.linspace(10, 120, 50), "gamma",
    ...                             np.linspace(0.02, 0.4, 40))
    >>> smap.max_real.shape
    (40, 50)
    """
    vehicle = load_vehicle(vehicle)
    names = parameter_names(parameter)
    values = np.atleast_1d(np.asarray(values, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if values.ndim != 1 or speeds.ndim != 1 or not (values.size and speeds.size):
        raise ValueError(f"speeds and values must be non-empty one-dimensional arrays, got "
                         f"shapes {speeds.shape} and {values.shape}")
    _validate.speeds(speeds)
    matrices = [linear_model(_with(vehicle, names, value)).state_matrices for value in values]
    a0 = np.stack([m[0] for m in matrices])
    a1 = np.stack([m[1] for m in matrices])
    inv_speed = 1.0 / speeds
    shape = (len(values), len(speeds))
    max_real, min_damping, growth = np.empty(shape), np.empty(shape), np.empty(shape)
    step = max(1, BATCH // len(speeds))
    for i in range(0, len(values), step):
        block = slice(i, i + step)
        poles_ = _dense.eigvals(a0[block, None] + a1[block, None] * inv_speed[:, None, None])
        max_real[block] = poles_.real.max(axis=-1)
        min_damping[block] = damping_ratio(poles_).min(axis=-1)
        growth[block] = _growth(poles_, _floor(a0[block], a1[block], speeds))
    name, unit, description = _describe(names)
    return StabilityMap(vehicle.name, name, unit, description, values, speeds, max_real,
                        min_damping, growth)


def _status_text(result):
    if result.status == "critical":
        return f"{result.speed:.6g} m/s"
    if result.status == "stable":
        return f"stable up to {result.v_max:g} m/s"
    return f"unstable from {result.v_min:g} m/s"


def solve_parameter(vehicle, parameter, critical_speed, bracket=None, tol=1e-3, **kwargs):
    """The value of a parameter for which the vehicle's critical speed is a given one.

    Brent's method on the parameter, each step a :func:`critical_speed` to ``tol / 10``
    (docs/model.md "Presets": the seed preset's ``k_px = k_py`` is calibrated this way).

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    parameter : str or tuple of str
        Parameter name; several names are all set to the same value.
    critical_speed : float
        The wanted critical speed [m/s], > 0.
    bracket : (float, float), optional
        Values of the parameter (in its unit) between which the critical speed passes the
        target. Default: a tenth and ten times the vehicle's value (which must then be > 0).
    tol : float
        The critical speed at the returned value is within ``tol`` of the target [m/s].
    **kwargs
        Passed to :func:`critical_speed` (``v_min``, ``v_max`` [m/s], ``n_grid``); ``v_max``
        defaults to ``max(2 * critical_speed, 150)``.

    Returns
    -------
    float
        The parameter value.

    Raises
    ------
    ValueError
        When the critical speed does not pass the target between the bracket's ends (the
        message gives the critical speed at each end); VehicleError for an unknown name.

    Examples
    --------
    >>> import railss
    >>> value = railss.solve_parameter("seed", ("k_px", "k_py"), 61.0, (3e5, 3e6))
    >>> float(f"{value:.4g}")
    1189000.0
    """
    vehicle = load_vehicle(vehicle)
    names = parameter_names(parameter)
    target = float(critical_speed)
    if not (math.isfinite(target) and target > 0):
        raise ValueError(f"the wanted critical speed must be > 0 m/s, got "
                         f"{_validate.show(critical_speed)}")
    kwargs.setdefault("v_max", max(2 * target, 150.0))
    name, unit, _ = _describe(names)

    if bracket is None:
        value = getattr(vehicle, names[0])
        if value <= 0:
            raise ValueError(f"{name} is {value:g} [{unit}]: give a bracket of values to "
                             f"search between")
        bracket = (value / 10, value * 10)

    def result_at(value):
        return _critical(_with(vehicle, names, value), tol=tol / 10, **kwargs)

    def miss(result):
        # Below the range counts as slower than any target, above it as faster.
        if result.status == "critical":
            return result.speed - target
        return -math.inf if result.status == "unstable" else math.inf

    low, high = (float(x) for x in bracket)
    ends = [result_at(x) for x in (low, high)]
    if not (miss(ends[0]) * miss(ends[1]) < 0):
        raise ValueError(
            f"target out of reach: the critical speed does not pass {target:g} m/s for {name}"
            f" between {low:g} and {high:g} [{unit}] (critical speed there: "
            f"{_status_text(ends[0])} and {_status_text(ends[1])}); widen or move the bracket")
    return optimize.brentq(lambda x: miss(result_at(x)), low, high,
                           xtol=1e-12 * max(abs(low), abs(high)), rtol=1e-7)


# -- sensitivity ------------------------------------------------------------------------------


def sensitivity(vehicle, parameters=None, rel_step=0.01, tol=1e-6, progress=False, **kwargs):
    """Relative change of the critical speed per relative change of each parameter.

    The elasticity ``(p / v_cr) d v_cr / d p`` by central differences: ``(v_cr(p (1 + h)) -
    v_cr(p (1 - h))) / (2 h v_cr(p))``, ``h = rel_step``. docs/model.md "Track input and
    stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    parameters : sequence of str, optional
        Numeric parameter names; default every numeric parameter that is not zero and finite
        (so the optional elements appear when fitted; ``k_yd = inf``, rigid mountings, does
        not).
    rel_step : float
        Relative step ``h`` [-], ``0 < h < 1``.
    tol : float
        Tolerance of each critical speed [m/s]; small, since differences of them are taken.
    progress : bool or None
        A progress bar on stderr: True always, False (default) never, None only on a
        terminal.
    **kwargs
        Passed to :func:`critical_speed` (``v_min``, ``v_max`` [m/s], ``n_grid``).

    Returns
    -------
    pandas.DataFrame
        Columns ``parameter``, ``value`` (its unit), ``unit``, ``description``,
        ``critical_speed_minus`` and ``critical_speed_plus`` [m/s] (at ``p (1 -+ h)``, NaN
        when not critical) and ``sensitivity`` [-], sorted by ``|sensitivity|``, largest
        first. ``attrs`` holds ``vehicle``, ``critical_speed`` [m/s] and ``rel_step``.

    Raises
    ------
    ValueError
        When the vehicle has no critical speed in the range, or a parameter given is zero or
        infinite.
    """
    vehicle = load_vehicle(vehicle)
    if not (0 < rel_step < 1):
        raise ValueError(f"rel_step must be between 0 and 1, got {_validate.show(rel_step)}")
    values = vehicle.parameters()
    if parameters is None:
        names = [p for p, value in values.items() if value != 0 and math.isfinite(value)]
    else:
        names = list(parameter_names(parameters))
        zero = [p for p in names if values[p] == 0 or not math.isfinite(values[p])]
        if zero:
            raise ValueError(f"parameter(s) {', '.join(zero)} are zero or infinite: a "
                             "relative change of them is undefined")
    base = critical_speed(vehicle, tol=tol, **kwargs)
    if base.status != "critical":
        raise ValueError(f"vehicle {vehicle.name!r} has no critical speed in the range "
                         f"({_status_text(base)}): its sensitivity is undefined")

    def speed_at(name, factor):
        result = critical_speed(vehicle.replace(**{name: values[name] * factor}), tol=tol,
                                **kwargs)
        return result.speed if result.status == "critical" else math.nan

    rows = []
    for name in progress_bar(names, desc="sensitivity", progress=progress):
        minus, plus = speed_at(name, 1 - rel_step), speed_at(name, 1 + rel_step)
        rows.append({"parameter": name, "value": values[name], "unit": PARAMETER_UNITS[name],
                     "description": _DESCRIPTIONS[name], "critical_speed_minus": minus,
                     "critical_speed_plus": plus,
                     "sensitivity": (plus - minus) / (2 * rel_step * base.speed)})
    table = pd.DataFrame(rows)
    table = table.iloc[np.argsort(-table["sensitivity"].abs().fillna(-1).to_numpy(),
                                  kind="stable")].reset_index(drop=True)
    table.attrs.update(vehicle=vehicle.name, critical_speed=base.speed, rel_step=rel_step)
    return table
