"""Crossings of the imaginary axis: the speeds where a pole of A(v) = A_0 + A_1/v is on the
imaginary axis, found exactly as eigenvalues of matrix pencils in mu = 1/v (docs/stability.md,
"Exact crossings"), each refined and verified by :func:`newton`, the one Newton refiner of the
package (also the grid method's, with its bisection safeguard).

- A pair ``s = +-i w`` sits on the axis exactly where ``lambda_i + lambda_j = 0`` for two
  eigenvalues of ``A``, i.e. where the bialternate product ``2A (.) I`` (order ``n(n-1)/2``,
  eigenvalues ``lambda_i + lambda_j``, ``i < j``) is singular. ``2A (.) I`` is linear in ``A``,
  so ``2A(mu) (.) I = B_0 + mu B_1`` and the crossings are eigenvalues of that pencil
  (Guckenheimer, Myers and Sturmfels, "Computing Hopf bifurcations I", SIAM J. Numer. Anal. 34
  (1997) 1-21; Govaerts, "Numerical Methods for Bifurcations of Dynamical Equilibria", SIAM
  2000). Real pairs ``+-lambda`` ("neutral saddles") make it singular too: candidates only.
- A real pole passes zero where ``det(A_0 + mu A_1) = 0``: the ``n x n`` pencil.

An undamped mode or a rigid-body zero that does not depend on speed makes a pencil singular
(its determinant vanishes at every ``mu``); a rank-completing perturbation makes it regular
without moving the true eigenvalues (:func:`_pencil_eigenvalues`).

:func:`exact_crossings` (every crossing of a LinearModel in a speed range), :func:`newton`,
:func:`crossing_table` and the pencil functions are shared by the modules of this package and
documented for tests and benchmarks; only :func:`hopf_crossings` is exported from ``railss``.
Its result is a :class:`CrossingTable`.
"""

import dataclasses
import functools
import math
import typing

import numpy as np
import pandas as pd
from scipy import linalg

from .. import _dense, _validate
from ..config import defaults
from ..model import linear_model
from ..vehicle_file import load_vehicle
from .labels import eigenpair_label
from .spectrum import FLOOR
from .._results import ResultTable

__all__ = ["CrossingTable", "hopf_crossings", "exact_crossings", "crossing_table",
           "CROSSING_COLUMNS", "newton",
           "Root", "transversal", "bialternate", "Pencil", "reduce", "candidates",
           "eig_with_derivative"]

#: Singular values of A_1 below this share of the largest count as zero (A_1 is the creep
#: damping: its zero columns and rows are structural, far below this).
RANK_TOL = 1e-12
#: An eigenvalue sum lambda_i + lambda_j below this share of |lambda_i| + |lambda_j| is zero.
ZERO_SUM_TOL = 1e-8
#: An eigenvalue is simple enough to follow when |w^H u| >= this (unit eigenvectors): the
#: reciprocal of its condition number.
SIMPLE_TOL = 1e-6
#: A candidate mu is taken as real when |Im mu| <= this times |mu| (then verified).
REAL_TOL = 1e-6


@functools.lru_cache(maxsize=8)
def _pairs(n):
    """Index arrays of ``2A (.) I`` for order ``n`` (see :func:`bialternate`)."""
    p, q = np.tril_indices(n, -1)  # the basis e_p ^ e_q, p > q, in this order
    index = np.zeros((n, n), dtype=np.intp)
    index[p, q] = index[q, p] = np.arange(p.size)
    i = np.broadcast_to(np.arange(n), (p.size, n))
    column = np.broadcast_to(np.arange(p.size)[:, None], (p.size, n))
    terms = []
    # Column (p, q) is A e_p ^ e_q + e_p ^ A e_q = sum_i a_ip e_i ^ e_q + sum_i a_iq e_p ^ e_i,
    # and e_x ^ e_y = sign(x - y) times the basis vector of the pair {x, y}.
    for fixed, moving_col, sign_of in ((q, p, lambda i, f: i > f), (p, q, lambda i, f: f > i)):
        keep = i != fixed[:, None]
        rows = index[i, fixed[:, None]][keep]
        cols = column[keep]
        a_rows = i[keep]
        a_cols = np.broadcast_to(moving_col[:, None], i.shape)[keep]
        sign = np.where(sign_of(i, fixed[:, None]), 1.0, -1.0)[keep]
        terms.append((rows, cols, a_rows, a_cols, sign))
    return p, q, tuple(terms)


def bialternate(a):
    """The bialternate product ``2A (.) I`` of a square matrix, order ``n(n-1)/2``.

    The action of ``A (x) I + I (x) A`` on the antisymmetric tensors ``e_p ^ e_q`` (``p > q``,
    in the order of ``numpy.tril_indices(n, -1)``): its eigenvalues are ``lambda_i +
    lambda_j``, ``i < j``, for the eigenvalues ``lambda`` of ``A`` (Govaerts 2000; Guckenheimer,
    Myers and Sturmfels 1997). Built from index arrays: ``2 (n - 1)`` entries per column.
    """
    a = np.asarray(a)
    n = a.shape[-1]
    p, _, ((r1, c1, i1, j1, s1), (r2, c2, i2, j2, s2)) = _pairs(n)
    out = np.zeros((p.size, p.size), dtype=np.result_type(a, float))
    out[r1, c1] = s1 * a[i1, j1]
    out[r2, c2] += s2 * a[i2, j2]  # the two sums meet only on the diagonal, a_pp + a_qq
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class Pencil:
    """``A(mu) = a0 + mu a1`` balanced and rotated (:func:`reduce`): the same poles.

    ``a1``'s columns from ``rank`` on are exactly zero.
    """

    a0: np.ndarray
    a1: np.ndarray
    rank: int


def reduce(a0, a1, mu_mid):
    """Balance ``A(mu) = a0 + mu a1`` and rotate it so that ``a1`` has nonzero columns only up
    to its rank. Both are similarities (diagonal, orthogonal): the poles are those of ``A``.

    ``mu_mid`` [s/m] picks the matrix the balancing scales are taken from.
    """
    scale, _ = linalg.matrix_balance(a0 + mu_mid * a1, permute=False, separate=True)[1]
    a0 = a0 / scale[:, None] * scale[None, :]
    a1 = a1 / scale[:, None] * scale[None, :]
    # A_1 T = [U S, 0] for the right singular vectors T: then 2 A_1 (.) I has few nonzero columns.
    _, s, vt = linalg.svd(a1)
    rank = int(np.sum(s > RANK_TOL * s[0])) if s.size and s[0] > 0 else 0
    a0, a1 = vt @ a0 @ vt.T, vt @ a1 @ vt.T
    a1[:, rank:] = 0.0
    return Pencil(a0, a1, rank)


def _pencil_eigenvalues(b0, b1, columns, shift, deficiency):
    """Finite eigenvalues ``mu`` of ``det(b0 + mu b1) = 0``, ``b1`` zero outside ``columns``.

    Shift and invert: ``(b0 + mu b1) x = 0`` is ``G x = -x / (mu - shift)`` with ``G = (b0 +
    shift b1)^-1 b1``. Written ``b1 = L R^T`` (``L`` the nonzero columns, ``R`` selecting them),
    the nonzero eigenvalues of ``G`` are those of ``R^T (b0 + shift b1)^-1 L``: a standard
    eigenproblem of the order of the rank instead of a generalised one with a mostly infinite
    spectrum.

    A pencil singular at every ``mu`` (normal rank short by ``deficiency``: an undamped mode or
    a rigid-body zero that does not depend on speed) is made regular by a random perturbation
    ``tau U (1 + mu) V^T`` of that rank. It keeps the true eigenvalues, puts ``deficiency`` of
    them at ``mu = -1`` (outside any speed range) and the rest at random places, which the
    verification discards (Hochstenbach, Mehl and Plestenjak, "Solving singular generalized
    eigenvalue problems by a rank-completing perturbation", SIAM J. Matrix Anal. Appl. 40
    (2019) 1022-1046).
    """
    m = b0.shape[0]
    left = b1[:, columns]
    right = np.zeros((m, len(columns)))
    right[columns, np.arange(len(columns))] = 1.0
    matrix = b0 + shift * b1
    if deficiency:
        rng = np.random.default_rng(0)  # reproducible
        u = linalg.qr(rng.standard_normal((m, deficiency)), mode="economic")[0]
        v = linalg.qr(rng.standard_normal((m, deficiency)), mode="economic")[0]
        tau = linalg.norm(matrix, 1) / np.sqrt(m)
        left = np.hstack([left, tau * u])
        right = np.hstack([right, v])
        matrix = matrix + (1 + shift) * tau * (u @ v.T)
    if not left.shape[1]:
        return np.array([], dtype=complex)
    with np.errstate(all="ignore"):
        g = linalg.solve(matrix, left, check_finite=False)
    theta = linalg.eigvals(right.T @ g, check_finite=False)
    with np.errstate(divide="ignore"):
        return shift - 1.0 / theta[theta != 0]


def _deficiencies(pencil, mus, floor):
    """Normal-rank deficiencies ``(bialternate, det)`` of the two pencils: the eigenvalue sums
    ``lambda_i + lambda_j`` that are zero, and the eigenvalues at the origin, at every one of
    the speeds ``1 / mus`` (a zero at every speed is structural, not a crossing).
    """
    sums, zeros = [], []
    for mu, small in zip(mus, floor):
        values = linalg.eigvals(pencil.a0 + mu * pencil.a1, check_finite=False)
        at_origin = np.abs(values) <= small
        i, j = np.triu_indices(values.size, 1)
        size = np.abs(values[i]) + np.abs(values[j])
        zero_sum = (np.abs(values[i] + values[j]) <= ZERO_SUM_TOL * size) | (
            at_origin[i] & at_origin[j])
        sums.append(int(np.sum(zero_sum)))
        zeros.append(int(np.sum(at_origin)))
    return min(sums), min(zeros)


def candidates(pencil, mu_lo, mu_hi, floor):
    """Candidate ``mu`` [s/m] in ``[mu_lo, mu_hi]`` (widened a little): ``(hopf, real)``.

    ``hopf`` from the bialternate pencil (an eigenvalue pair summing to zero: on the axis, or a
    neutral saddle), ``real`` from ``det A(mu) = 0``; both to be verified. ``floor(mu)`` [1/s]
    is the size below which a pole sits at the origin.
    """
    shift = np.sqrt(mu_lo * mu_hi) * (1 + 0.1 / np.pi)  # inside the range, at no special point
    probes = (shift, mu_lo + (mu_hi - mu_lo) / np.e)
    hopf_deficiency, real_deficiency = _deficiencies(pencil, probes, [floor(mu) for mu in probes])
    n = pencil.a0.shape[0]
    hopf = np.array([], dtype=complex)
    if n >= 2:
        _, q, _ = _pairs(n)
        # 2 A_1 (.) I: column (p, q) vanishes unless q < rank (A_1's columns from rank on are 0)
        hopf = _pencil_eigenvalues(bialternate(pencil.a0), bialternate(pencil.a1),
                                   np.flatnonzero(q < pencil.rank), shift, hopf_deficiency)
    real = _pencil_eigenvalues(pencil.a0, pencil.a1, np.arange(pencil.rank), shift,
                               real_deficiency)

    def in_range(mu):
        mu = mu[np.isfinite(mu) & (np.abs(mu.imag) <= REAL_TOL * np.abs(mu))].real
        return np.sort(mu[(mu >= mu_lo * (1 - REAL_TOL)) & (mu <= mu_hi * (1 + REAL_TOL))])

    return in_range(hopf), in_range(real)


def eig_with_derivative(a0, a1, v):
    """Eigenvalues of ``A(v)``, right eigenvectors and ``ds/dv`` of each simple eigenvalue.

    ``ds/dv = w^H (dA/dv) u / (w^H u) = -(w^H A_1 u) / (v^2 w^H u)`` for the unit right and
    left eigenvectors ``u``, ``w`` (first-order perturbation of a simple eigenvalue). NaN where
    ``|w^H u| < SIMPLE_TOL``: a (nearly) defective eigenvalue, such as a rigid-body double
    zero split by rounding, has no derivative to follow.
    """
    values, left, right = linalg.eig(a0 + a1 / v, left=True, right=True, check_finite=False)
    numerator = np.einsum("ik,ij,jk->k", left.conj(), a1, right)
    denominator = np.einsum("ik,ik->k", left.conj(), right)
    with np.errstate(all="ignore"):
        derivative = -numerator / (v * v * denominator)
    derivative[np.abs(denominator) < SIMPLE_TOL] = np.nan
    return values, right, derivative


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


class Root(typing.NamedTuple):
    """A pole on the imaginary axis found by :func:`newton`."""

    speed: float        #: the crossing speed [m/s]
    pole: complex       #: the pole s at the last eigenvalue solve [rad/s]
    rate: complex       #: its ds/dv [1/s per m/s]
    values: np.ndarray  #: the eigenvalues of A(v) at the last solve [rad/s]
    vectors: np.ndarray  #: their right eigenvectors (columns)
    index: int          #: the followed pole's index in ``values``


def newton(a0, a1, v, pick, xtol=None, steps=NEWTON_STEPS, scale=None, bracket=None):
    """Newton's method on ``Re s(v) = 0`` for one pole of ``A(v) = a0 + a1 / v``.

    The one refiner of the crossings: the exact method's (from a candidate, ``scale`` given)
    and the grid method's (between two grid speeds, ``bracket`` given). ``ds/dv = -(w^H A_1 u)
    / (v^2 w^H u)`` (:func:`eig_with_derivative`); the step is ``-Re s / Re ds/dv``.

    Parameters
    ----------
    a0, a1 : ndarray
        ``A(v) = a0 + a1 / v``, ``(n, n)``.
    v : float
        The first speed [m/s], > 0.
    pick : callable
        ``pick(v, values, derivatives)`` chooses the pole to follow at the first speed (and,
        with ``bracket``, after each bisection): an index, or None (no such pole: no
        crossing). After a Newton step the pole followed is the one nearest its predicted
        position.
    xtol : float, optional
        Stop when the step is at most this [m/s] (default ``1e-10 v``).
    steps : int
        Eigenvalue solves at most: without ``bracket``, no convergence by then is no crossing;
        with it, the middle of the bracket is returned.
    scale : callable, optional
        ``scale(v)``, a bound on ``||A(v)||`` [1/s]: the pole followed must cross
        transversally (:func:`transversal`), else there is no crossing.
    bracket : (float, float, callable), optional
        ``(lo, hi, side)``, speeds [m/s] on either side of the crossing, and ``side(v,
        values)``, True where ``v`` is on ``hi``'s side. The safeguard: each solve narrows the
        bracket, a Newton step out of it is replaced by bisection (the pole picked afresh), and
        a bracket narrower than ``xtol`` stops. Without it a step must stay in ``(0, 2 v)``.

    Returns
    -------
    (Root or None, int)
        The crossing and the number of eigenvalue solves; None when no transversal pole
        converges (never with ``bracket``).
    """
    lo, hi, side = bracket if bracket is not None else (None, None, None)
    predicted = None
    for solves in range(1, steps + 1):
        values, vectors, derivative = eig_with_derivative(a0, a1, v)
        if bracket is not None:
            if side(v, values):
                hi = v
            else:
                lo = v
        if predicted is None:
            k = pick(v, values, derivative)
            if k is None:
                return None, solves
        else:
            k = int(np.argmin(np.abs(values - predicted)))
        s, ds = values[k], derivative[k]
        if scale is not None and not transversal(ds, v, scale(v)):
            return None, solves
        step = -s.real / ds.real if np.isfinite(ds.real) and ds.real != 0 else math.inf
        tol = xtol if xtol is not None else 1e-10 * v
        if abs(step) <= tol:
            return Root(v + step, s, ds, values, vectors, k), solves
        if bracket is None:
            if not (0 < v + step < 2 * v):
                return None, solves
        elif hi - lo <= tol or solves >= steps:
            return Root(0.5 * (lo + hi), s, ds, values, vectors, k), solves
        elif not lo < v + step < hi:  # Newton left the bracket: bisect, pick the pole afresh
            predicted, v = None, 0.5 * (lo + hi)
            continue
        predicted = s + ds * step
        v = v + step
    return None, steps


def transversal(derivative, v, scale):
    """The poles whose real part moves with speed: ``|Re ds/dv| v >= TRANSVERSAL ||A(v)||``."""
    rate = np.abs(derivative.real) * v
    return np.isfinite(rate) & (rate >= TRANSVERSAL * scale)


def _hopf_pick(floor, scale):
    """Chooses the pole with Im s > 0 nearest the axis among those that move with speed, if
    within SCREEN (a ``pick`` of :func:`newton`; ``floor`` [1/s], ``scale(v)`` [1/s]): an
    undamped speed-independent mode is on the axis everywhere and must not be taken for the
    crossing one.
    """
    def pick(v, values, derivative):
        ratio = np.abs(values.real) / np.abs(values)
        ok = ((values.imag > 0) & (np.abs(values) > floor) & (ratio <= SCREEN)
              & transversal(derivative, v, scale(v)))
        return int(np.argmin(np.where(ok, ratio, np.inf))) if ok.any() else None
    return pick


def _real_pick(scale):
    """Chooses the real pole nearest zero among those that move with speed, if within
    SCREEN ||A|| (a ``pick`` of :func:`newton`; ``scale(v)`` [1/s]).
    """
    def pick(v, values, derivative):
        ok = ((values.imag == 0) & (np.abs(values) <= SCREEN * scale(v))
              & transversal(derivative, v, scale(v)))
        return int(np.argmin(np.where(ok, np.abs(values), np.inf))) if ok.any() else None
    return pick


def exact_crossings(model, v_min, v_max):
    """Every crossing of the imaginary axis in ``[v_min, v_max]`` [m/s], verified.

    ``model`` is a LinearModel (or any object with its ``state_matrices``,
    ``state_matrix(v)``, ``coordinates``, ``M`` and ``internal``); :func:`hopf_crossings` is
    this for a vehicle. Returns the rows of the table (dicts with the keys of
    :data:`CROSSING_COLUMNS`, sorted by speed) and the number of eigenvalue problems solved.
    """
    a0, a1, _ = model.state_matrices
    norm0, norm1 = np.linalg.norm(a0, 1), np.linalg.norm(a1, 1)

    def floor(mu):  # the origin floor of spectrum.origin_floor, as a function of mu = 1/v
        return FLOOR * np.sqrt(np.finfo(float).eps * (norm0 + norm1 * mu))

    def scale(v):
        return norm0 + norm1 / v

    mu_lo, mu_hi = 1.0 / v_max, 1.0 / v_min
    found = []
    with _dense.single_threaded_blas():
        pencil = reduce(a0, a1, math.sqrt(mu_lo * mu_hi))
        hopf, real = candidates(pencil, mu_lo, mu_hi, floor)
        n_solves = 4  # two probes of the pencils' structure, the two pencils
        for kind, mus in (("hopf", hopf), ("real", real)):
            for mu in mus:
                v = 1.0 / mu
                pick = _hopf_pick(floor(mu), scale) if kind == "hopf" else _real_pick(scale)
                hit, solves = newton(pencil.a0, pencil.a1, v, pick, scale=scale)
                n_solves += solves
                if hit is None:
                    continue
                speed, s, ds = hit.speed, hit.pole, hit.rate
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
                         "mode": eigenpair_label(model, values[i], vectors[i], k),
                         "kind": kind, "pole": complex(pole), "rate": float(ds.real)})
    return rows, n_solves


#: The columns of :func:`hopf_crossings` (and of :attr:`CriticalSpeed.crossings`).
CROSSING_COLUMNS = ["speed", "frequency", "direction", "mode", "kind", "pole", "rate"]


@dataclasses.dataclass(frozen=True, eq=False)
class CrossingTable(ResultTable):
    """The crossings of the imaginary axis in a speed range (:func:`hopf_crossings`, and
    :attr:`railss.CriticalSpeed.crossings`).

    Column access ``table["speed"]`` (a copy, ``pandas.Series``) and ``len(table)`` work on
    the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns, one row per crossing by speed: ``speed`` [m/s]; ``frequency`` ``|Im s| / 2 pi``
    [Hz] (0 for a real pole); ``direction`` +1 into the right half-plane as the speed rises,
    -1 out of it; ``mode``, the label (docs/stability.md); ``kind`` ``"hopf"`` (a pair) or
    ``"real"``; ``pole`` ``s`` at that speed (``Im s >= 0``) [rad/s]; ``rate`` ``Re ds/dv``
    [1/s per m/s].

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    v_min, v_max : float
        The speed range searched [m/s].
    method : {"exact", "grid"}
        ``"exact"``: every crossing in the range; ``"grid"``: the sign changes a grid search
        found and refined (:func:`railss.critical_speed`).
    n_solves : int
        Number of eigenvalue problems solved.
    n_grid : int or None
        Number of grid speeds of a grid search; None for the exact method.
    """

    vehicle: str
    v_min: float
    v_max: float
    method: str
    n_solves: int
    n_grid: int | None = None
    CONTEXT = ("vehicle", "v_min", "v_max", "method", "n_solves", "n_grid")

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.critical_speed_plot`; returns its Figure."""
        from ..stability_plot import critical_speed_plot

        return critical_speed_plot(self, **kwargs)


def crossing_table(rows, vehicle, v_min, v_max, method, n_solves, n_grid=None):
    """The :class:`CrossingTable` of :func:`hopf_crossings` from its rows, ``vehicle`` (the
    name), the range [m/s], ``method`` (``"exact"``, ``"grid"``), the number of eigenvalue
    solves and, for a grid search, the number of grid speeds."""
    table = pd.DataFrame(rows, columns=CROSSING_COLUMNS).astype(
        {"speed": float, "frequency": float, "direction": int, "rate": float})
    return CrossingTable(table, vehicle=vehicle, v_min=float(v_min), v_max=float(v_max),
                         method=method, n_solves=n_solves,
                         n_grid=None if n_grid is None else int(n_grid))


def hopf_crossings(vehicle, v_min=None, v_max=None):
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
    v_min, v_max : float, optional
        Speed range [m/s], ``0 < v_min < v_max`` (default, as for :func:`railss.critical_speed`,
        ``railss.defaults["critical_speed.v_min"]``, ``["critical_speed.v_max"]``: 1 and
        150 m/s).

    Returns
    -------
    CrossingTable
        One row per crossing, by speed: ``speed`` [m/s]; ``frequency`` ``|Im s| / 2 pi`` [Hz]
        (0 for a real pole); ``direction`` +1 into the right half-plane as the speed rises, -1
        out of it (the sign of ``Re ds/dv``); ``mode``, the label (docs/stability.md);
        ``kind`` ``"hopf"`` (a pair: the unstable count changes by 2) or ``"real"`` (by 1);
        ``pole`` ``s`` at that speed (``Im s >= 0``) [rad/s]; ``rate`` ``Re ds/dv`` [1/s per
        m/s]. ``vehicle``, ``v_min``, ``v_max``, ``method`` and ``n_solves`` are its
        attributes, and constant columns of ``to_pandas()``.

    Examples
    --------
    >>> import railss
    >>> table = railss.hopf_crossings("seed", 1.0, 150.0)
    >>> table["speed"].round(2).tolist(), table["direction"].tolist()
    ([60.99, 67.62, 145.57], [1, 1, 1])
    """
    v_min = defaults["critical_speed.v_min"] if v_min is None else v_min
    v_max = defaults["critical_speed.v_max"] if v_max is None else v_max
    v_min, v_max = _validate.speed_range(v_min, v_max)
    vehicle = load_vehicle(vehicle)
    rows, n_solves = exact_crossings(linear_model(vehicle), float(v_min), float(v_max))
    return crossing_table(rows, vehicle.name, v_min, v_max, "exact", n_solves)
