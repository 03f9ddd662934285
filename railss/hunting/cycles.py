"""Limit cycles of the nonlinear vehicle: periodic solutions by shooting, continued in speed
from the linear model's Hopf crossings (docs/limit_cycles.md).

A periodic solution ``x(t + T) = x(t)`` of ``x' = f(x, 0, v)`` (a perfect track) is a zero of

    F(x0, T, v) = phi(T, x0; v) - x0

(``phi`` the flow) with a phase condition ``f_ref . (x0 - x_ref) = 0`` (the orbit's start on the
plane through the previous orbit's start, normal to its velocity there). Pseudo-arclength
continuation adds ``tau . (z - z_prev) = ds`` for ``z = (x0, T, v)`` and the branch's unit
tangent ``tau`` (in the metric of :class:`_Scale`), and solves the ``N + 2`` equations by
Newton's method. The Jacobian's block ``d phi / d x0`` is the monodromy matrix, whose
eigenvalues, less the trivial one (``f(x0)`` is an eigenvector with eigenvalue 1), are the
Floquet multipliers.

The monodromy comes from central differences of ``2 N + 4`` neighbouring trajectories
integrated with the orbit (:class:`_Shooting`): the model's right-hand side takes many states
at once, so they cost about 1.6 times the orbit alone; they share a time grid frozen for each
point, so that the differences are those of one map, and each ends its steps exactly where it
meets a flange (the flange force is only continuous there). The trivial multiplier checks the
monodromy's accuracy, and the grid is refined where it is not met.
"""

import dataclasses
import functools
import math
import typing

import numba
import numpy as np
import pandas as pd
from scipy import linalg

from .. import _progress, _validate
from ..config import defaults
from ..model.nonlinear_kernel import rates
from ..model.nonlinear_system import nonlinear_model_of
from ..response import derailment_limit, simulate_nonlinear
from ..stability import hopf_crossings
from ..vehicle_file import load_vehicle
from .._results import ResultTable

__all__ = ["LimitCycles", "limit_cycles", "centre_vehicle", "BRANCHES", "CYCLE_COLUMNS",
           "NO_BRANCH"]

#: The status of a result with no branch.
NO_BRANCH = "no branch found"

#: The columns of :class:`LimitCycles` (``amplitude_w1 ..`` as many as the wheelsets).
CYCLE_COLUMNS = ["branch", "speed", "period", "frequency", "amplitude"]
_TAIL_COLUMNS = ["floquet", "trivial", "stable", "kind"]

#: Amplitude of ``y_w1`` of the first orbit of a branch [m]: small enough that the orbit is
#: the Hopf eigenvector's, large enough that the shooting is well conditioned.
FIRST_AMPLITUDE = 2e-4
#: Where no orbit converges there, the first amplitude is quartered down to this share of it
#: (a contact table's rolling-radius difference may jump within 0.2 mm of the centre).
SMALLEST_FIRST = 1e-2
#: Largest and smallest pseudo-arclength step (in the metric of _Scale: about 1 mm of
#: amplitude or 1 m/s of speed per unit).
MAX_STEP = 4.0
MIN_STEP = 1e-3
#: Newton's method on one point: at most this many iterations; converged when the scaled
#: update is below NEWTON_TOL.
NEWTON_STEPS = 7
NEWTON_TOL = 1e-7
#: From the second iteration on (the third on a branch's first orbit), each update must be
#: below this share of the one before (where the flange's kink is near the orbit, Newton's
#: method may cycle instead).
CONTRACTION = 0.5
#: The step grows after a point that took at most EASY iterations, and shrinks by half after a
#: failure or a turn of the tangent by more than MAX_TURN [rad].
EASY = 3
MAX_TURN = 0.35
#: The predictor bends with the branch's curvature where the tangent turned by less than this
#: [rad] over the last step (a larger turn is a grazing's bend, not a curvature).
CURVED = 0.1
#: Steps at most this long may turn further: a corner of the branch (where the flange starts
#: to act, its force only continuous in y) is passed, not refined forever.
CORNER_STEP = 0.05
#: A step may change a wheelset's amplitude by at most this many mm per unit of arclength.
JUMP = 3.0
#: A fold's speed is refined until its error estimate is below this [m/s].
FOLD_TOL = 5e-3
#: The tolerance of the time grid, relative to each state's largest value on the orbit (the
#: monodromy's accuracy is checked by the trivial multiplier: TRIVIAL_TOL).
RTOL = 1e-7
ATOL = 1e-13
#: A point whose trivial multiplier is further from 1 than this is converged again on a grid
#: of twice as many steps (the multiplier is the monodromy's accuracy check).
TRIVIAL_TOL = 5e-7
#: The longest step times the fastest pole's modulus: inside Dormand-Prince's stability
#: region (-3.3 on the real axis).
STABILITY = 2.5
#: The grid of a point's integrations stays for the next point while its largest error
#: estimate is below REGRID times the tolerance and the median above REGRID^-5 of it.
REGRID = 3.0
#: Relative step of the central differences of the monodromy, d phi/dT and d phi/dv: their
#: error is O(FD_STEP^2) against the rounding's 1e-13 / FD_STEP (measured).
FD_STEP = 1e-5
#: Samples of the orbit per step, for its amplitude and its meetings with a flange
#: (Dormand-Prince's dense output).
SUBSAMPLES = 8
#: Samples per period of :meth:`LimitCycles.orbit`, and its solve_ivp tolerance (DOP853).
SAMPLES = 256
ORBIT_RTOL = 1e-10
#: Newton steps at most on the ends of the steps shortened to meet a flange.
FLANGE_STEPS = 3
#: A multiplier is real when its imaginary part is below this.
REAL_TOL = 1e-9


class _Scale:
    """The metric of the continuation: each state over its share of the Hopf eigenvector
    normalised to 1 mm of ``y_w1`` (floored at 1 % of the largest share), root mean square
    over the states; the speed in m/s; the period over the Hopf period. One unit of arclength
    is about 1 mm of amplitude or 1 m/s of speed."""

    def __init__(self, sigma, period):
        self.sigma = sigma
        self.weights = np.concatenate([1.0 / (sigma * math.sqrt(sigma.size)),
                                       [1.0 / period, 1.0]])

    def dot(self, a, b):
        return float(np.dot(a * self.weights, b * self.weights))

    def norm(self, a):
        return math.sqrt(self.dot(a, a))

    def row(self, tangent):
        """The derivative of ``tangent . z`` in ``z``: the arclength equation's row."""
        return tangent * self.weights ** 2


class _Orbit:
    """One evaluation of the shooting map at ``z = (x0, T, v)``: the orbit's end, the
    monodromy ``d phi/d x0``, ``d phi/dT``, ``d phi/dv`` and the sampled orbit."""

    def __init__(self, z, end, monodromy, d_period, d_speed, samples):
        self.z, self.end, self.monodromy = z, end, monodromy
        self.d_period, self.d_speed, self.samples = d_period, d_speed, samples


class _Shooting:
    """The shooting map of a nonlinear model on a perfect track.

    Each point of a branch freezes a time grid: the steps, as fractions of the period, that
    scipy's RK45 takes on its predicted orbit at tolerance :data:`RTOL`. Newton's iterations
    then integrate on that grid with the same Dormand-Prince formulas, the orbit and its
    ``N + 2`` neighbours (one per state, one over ``T + dT``, one at ``v + dv``) at once: the
    map is a fixed function of ``z`` and its finite differences are its derivatives, where an
    adaptive integration's step choices would change from one iteration to the next (noise
    that stalls Newton's method once the flange's kink is inside the orbit). A step that meets
    a flange ends there, each column at its own meeting (:meth:`_to_flange`).
    """

    def __init__(self, model, sigma):
        self.model = model
        self.n = len(model.states)
        self.eta = np.zeros(len(model.inputs))
        self.sigma = sigma
        self.grid = None
        self.density = 1.0  # the grid's steps per RK45's at RTOL (raised where M is inexact)
        self.evaluations = 0
        law = model.law
        self.flange = math.isfinite(law.flange_clearance) and law.flange_stiffness > 0

    def rate(self, x, v):
        return self.model.rhs(x, self.eta, v)

    def freeze(self, z):
        """Set the time grid from an adaptive integration of the orbit at ``z`` alone;
        False where it fails."""
        from scipy.integrate import solve_ivp  # noqa: E402  (scipy.integrate: here only)

        n = self.n
        x0, period, v = z[:n], float(z[n]), float(z[n + 1])
        if not (period > 0 and v > 0 and np.all(np.isfinite(z))):
            return False
        with np.errstate(over="ignore", invalid="ignore"):
            solution = solve_ivp(lambda t, x: self.rate(x, v), (0.0, period), x0,
                                 method="RK45", rtol=RTOL, atol=ATOL,
                                 max_step=self._stable_step(x0, v))
        self.evaluations += solution.nfev
        if solution.status != 0 or not np.all(np.isfinite(solution.y)):
            return False
        k = math.ceil(self.density)
        self.grid = np.repeat(np.diff(solution.t) / (k * period), k)
        return True

    def _stable_step(self, x0, v):
        """The longest step [s] inside the Dormand-Prince stability region for the fastest
        pole of the Jacobian at the centred run and at ``x0``: the base orbit's error control
        does not see the fast creep and damper modes, which only the neighbours excite."""
        n = self.n
        radius = max(np.abs(np.linalg.eigvals(self.model.state_jacobian(x, self.eta, v)[0])).max()
                     for x in (np.zeros(n), x0))
        return STABILITY / radius

    def regrid(self, orbit, force=False):
        """Set the time grid for the next point from the error estimates of ``orbit``'s
        steps (the embedded fourth-order formula on the base orbit), as RK45's step control
        would choose them: free, where :meth:`freeze` integrates once more. The grid stays
        while its errors stay within :data:`REGRID` times the tolerance and its steps are not
        needlessly short: a new grid moves the fixed point by its discretisation error, which
        costs the next point a Newton iteration."""
        n = self.n
        period, v = float(orbit.z[n]), float(orbit.z[n + 1])
        starts, lengths, vectors, whole = orbit.steps
        # the error estimates relative to each state's largest value on the orbit
        errors = np.sqrt(np.mean((vectors / (ATOL + RTOL * orbit.peak)) ** 2, axis=1))
        if whole.any():  # a step shortened to meet a flange says nothing of its length
            starts, lengths, errors = starts[whole], lengths[whole], errors[whole]
        if not force and errors.max() <= REGRID and np.median(errors) >= REGRID ** -5:
            return
        factor = np.clip(0.9 * np.maximum(errors, 1e-12) ** -0.2, 0.2, 10.0)
        wanted = np.minimum(lengths * factor / self.density,
                            self._stable_step(orbit.z[:n], v) / period)

        def at(t):  # the wanted step of the (whole) step nearest to time t
            k = int(np.searchsorted(starts, t, side="right")) - 1
            if k >= 0 and t <= starts[k] + lengths[k]:
                return wanted[k]
            return min(wanted[max(k, 0)], wanted[min(k + 1, wanted.size - 1)])

        grid, t = [], 0.0
        while t < 1.0 - 1e-12:
            step = at(t)
            step = min(step, at(t + step), 1.0 - t)
            grid.append(step)
            t += step
        self.grid = np.array(grid)

    def __call__(self, z):
        """The :class:`_Orbit` at ``z`` on the frozen grid, or None where it fails.

        Each column keeps its own clock (a fraction of its own period) and ends a step where
        it meets a flange, at its own meeting (:meth:`_meetings`): a Runge-Kutta step across
        the kink errs by ``O(h dJ dt)`` for a kink ``dt`` inside it, so a split shared by all
        columns would put an ``O(h)`` error into the finite differences of the monodromy
        (measured: 5e-4 in ``M f - f``, against 1e-8), and a neighbour that touches a flange
        the base orbit just misses would cross it unsplit."""
        n = self.n
        x0, period, v = z[:n], float(z[n]), float(z[n + 1])
        if not (period > 0 and v > 0 and np.all(np.isfinite(z))):
            return None
        steps = FD_STEP * self.sigma
        d_period, dv = FD_STEP * period, FD_STEP * v
        # columns: the orbit; central differences: the orbit from x0 +- each state's step,
        # over T +- dT, at v +- dv
        columns = 2 * n + 5
        x = np.empty((n, columns))
        x[:] = x0[:, None]
        x[np.arange(n), 1 + np.arange(n)] += steps
        x[np.arange(n), 1 + n + np.arange(n)] -= steps
        periods = np.full(columns, period)
        periods[2 * n + 1:2 * n + 3] += (d_period, -d_period)
        speeds = np.full(columns, v)
        speeds[2 * n + 3:] += (dv, -dv)
        tableau = _dormand_prince()
        lateral = self.model.lateral
        stages = np.empty((7, n, columns))
        samples = [x0[lateral][:, None]]
        errors = []  # (start, length, error, whole) of the base orbit's steps, fractions of T
        peak = np.abs(x0)  # each state's largest value on the orbit
        clock = np.zeros(columns)
        on = np.full(columns, -1)  # the flange (2 w + side) each column's last step ended on
        targets = np.cumsum(self.grid)
        targets[-1] = 1.0
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            stages[6] = self.rate(x, speeds)
            self.evaluations += 1
            for target in targets:
                while np.any(clock < target - 1e-13):
                    span = np.maximum(target - clock, 0.0)  # a column that is there waits
                    h = span * periods
                    x_new = self._step(x, h, speeds, stages)
                    share = np.ones(columns)
                    meetings = self._meetings(x, h, stages, on, span > 0)
                    if meetings is not None:  # columns that meet a flange end there
                        x_new, share = self._to_flanges(x, h, speeds, stages, *meetings)
                    if span[0] > 0:
                        length = h[0] * share[0]
                        samples.append(x[lateral, 0][:, None] + length * (
                            stages[:, lateral, 0].T @ tableau.dense) @ tableau.powers)
                        errors.append((clock[0], length / period,
                                       length * (tableau.error @ stages[:, :, 0]),
                                       share[0] == 1.0 and on[0] < 0))
                        peak = np.maximum(peak, np.abs(x_new[:, 0]))
                    met = share < 1.0
                    on = np.where(span > 0, np.where(met, -1 if meetings is None
                                                     else meetings[1], -1), on)
                    clock = np.where(met, clock + span * share, np.maximum(clock, target))
                    x = x_new
        if not np.all(np.isfinite(x)):
            return None
        monodromy = (x[:, 1:n + 1] - x[:, n + 1:2 * n + 1]) / (2.0 * steps)
        orbit = _Orbit(np.array(z, dtype=float), x[:, 0], monodromy,
                       (x[:, 2 * n + 1] - x[:, 2 * n + 2]) / (2.0 * d_period),
                       (x[:, 2 * n + 3] - x[:, 2 * n + 4]) / (2.0 * dv), np.hstack(samples))
        orbit.steps = tuple(np.array(column) for column in zip(*errors))
        orbit.peak = peak
        return orbit

    def _step(self, x, h, speeds, stages):
        """One Dormand-Prince step of every column (steps ``h``, one per column) from ``x``,
        whose rates are ``stages[6]`` (first same as last); the stages, ``(7, N, columns)``,
        are written in place. Returns the new state."""
        tableau = _dormand_prince()
        x_new = _dormand_prince_step(np.ascontiguousarray(x), np.ascontiguousarray(h),
                                     np.ascontiguousarray(speeds), self.eta[:, None], stages,
                                     tableau.a, tableau.b, *self.model.kernel_constants)
        self.evaluations += 6
        return x_new

    def _meetings(self, x, h, stages, on, moving):
        """Where each moving column first meets a flange (``|y_wi| = y_f``) in its step, from
        the step's dense output: ``(fractions, flanges)`` (a fraction of 1 and flange -1 for a
        column that meets none; flange ``2 i`` is wheelset ``i``'s at ``+y_f``, ``2 i + 1`` at
        ``-y_f``), or None. ``on``: the flange each column starts on (the last step ended
        there), which is no new meeting."""
        if not self.flange:
            return None
        tableau = _dormand_prince()
        clearance = self.model.law.flange_clearance
        lateral = self.model.lateral
        if not _any_meeting(x, h, stages, lateral, tableau.dense, tableau.powers, clearance,
                            on, moving):
            return None  # most steps: no column meets a flange (the test below, compiled)
        y0 = x[lateral]  # (wheelsets, columns)
        q = np.einsum("swc,sk->wck", stages[:, lateral, :], tableau.dense)
        y = np.concatenate([y0[:, :, None], y0[:, :, None] + h[None, :, None]
                            * (q @ tableau.powers)], axis=2)  # (wheelsets, columns, samples)
        gaps = np.concatenate([y - clearance, -y - clearance])  # (flanges by sign, ...)
        # flange 2 i + side: rows i (at +y_f) and n_w + i (at -y_f) of gaps
        n_w = lateral.size
        start = on >= 0
        if start.any():  # the flange a column starts on: its first sample is on its side
            columns = np.nonzero(start)[0]
            rows = (on[columns] // 2) + n_w * (on[columns] % 2)
            gaps[rows, columns, 0] = gaps[rows, columns, 1]
        change = (np.signbit(gaps[:, :, :-1]) != np.signbit(gaps[:, :, 1:])) & moving[None, :, None]
        if not change.any():
            return None
        # each column's first sample interval with a change, and the flanges changing there
        hit = change.any(axis=0)  # (columns, intervals)
        first = np.argmax(hit, axis=1)
        rows, cols = np.nonzero(change[:, np.arange(x.shape[1]), first])
        k = first[cols]
        fractions = np.concatenate([[0.0], tableau.fractions])
        low, high = fractions[k], fractions[k + 1]
        side, wheelset = np.divmod(rows, n_w)
        sign = np.where(side == 1, -1.0, 1.0)
        # sign y(s) - y_f = 0 on the quartic dense output, by Newton's method from the chord
        # between the samples, for every (flange, column) that changes side
        a, b = gaps[rows, cols, k], gaps[rows, cols, k + 1]
        chord = low - a * (high - low) / (b - a)
        coefficients = (sign * h[cols])[:, None] * q[wheelset, cols]  # (pairs, 4)
        offset = sign * y0[wheelset, cols] - clearance
        exponents = np.arange(1, 5)
        root = chord
        for _ in range(4):
            value = offset + np.sum(coefficients * root[:, None] ** exponents, axis=1)
            slope = np.sum(coefficients * exponents * root[:, None] ** (exponents - 1), axis=1)
            root = root - value / slope
        root = np.where((root >= low - 1e-9) & (root <= high + 1e-9), root, chord)
        # each column's first meeting
        order = np.lexsort((root, cols))
        cols, root, flange = cols[order], root[order], (2 * wheelset + side)[order]
        keep = np.concatenate([[True], cols[1:] != cols[:-1]])
        s = np.ones(x.shape[1])
        flanges = np.full(x.shape[1], -1)
        s[cols[keep]], flanges[cols[keep]] = root[keep], flange[keep]
        return s, flanges

    def _to_flanges(self, x, h, speeds, stages, fractions, flanges):
        """The step of every column that meets a flange to that meeting (Newton's method on
        the end of the shortened step, from the dense output's root: within 1e-13 m of the
        flange), the others' whole: ``(x, shares)``, the stages rewritten for that step."""
        clearance = self.model.law.flange_clearance
        met = flanges >= 0
        columns = np.nonzero(met)[0]
        rows = self.model.lateral[flanges[columns] // 2]
        sign = np.where(flanges[columns] % 2 == 1, -1.0, 1.0)
        s = fractions.copy()
        start = stages[0].copy()  # the rates at the step's start
        for _ in range(FLANGE_STEPS):
            stages[6] = start
            x_new = self._step(x, h * s, speeds, stages)
            gap = sign * x_new[rows, columns] - clearance
            if np.max(np.abs(gap)) < 1e-11 * clearance:
                break
            rate = sign * x_new[self.model.n + rows, columns]
            s[columns] = np.clip(s[columns] - gap / (rate * h[columns]), 0.0, 1.0)
        return x_new, s


@numba.njit(cache=True)
def _dormand_prince_step(x, h, speeds, eta, stages, a, b, *constants):
    """:meth:`_Shooting._step` compiled around the compiled right-hand side (its Python and
    numpy overhead was most of a step's time): stages 1 to 6 from ``stages[6]``, the new state,
    its rates in ``stages[6]``."""
    stages[0] = stages[6]
    for s in range(1, 6):
        y = x.copy()
        for r in range(s):
            y += stages[r] * (a[s, r] * h)
        stages[s] = rates(y, eta, speeds, *constants)
    x_new = x.copy()
    for r in range(6):
        x_new += stages[r] * (b[r] * h)
    stages[6] = rates(x_new, eta, speeds, *constants)
    return x_new


@numba.njit(cache=True)
def _any_meeting(x, h, stages, lateral, dense, powers, clearance, on, moving):
    """Whether any moving column's dense output changes side of a flange between its samples
    in this step, as :meth:`_Shooting._meetings` tests it (the flange a column starts on does
    not count at the step's start)."""
    samples = powers.shape[1]
    q = np.empty(dense.shape[1])
    for c in range(x.shape[1]):
        if not moving[c]:
            continue
        for w in range(lateral.size):
            for k in range(dense.shape[1]):
                q[k] = 0.0
                for s in range(dense.shape[0]):
                    q[k] += stages[s, lateral[w], c] * dense[s, k]
            y0 = x[lateral[w], c]
            for side in range(2):
                sign = 1.0 if side == 0 else -1.0
                before = sign * y0 - clearance
                for m in range(samples):
                    y = y0
                    for k in range(q.size):
                        y += h[c] * q[k] * powers[k, m]
                    gap = sign * y - clearance
                    if m == 0 and on[c] == 2 * w + side:
                        before = gap  # it starts on this flange: no new meeting there
                    if (math.copysign(1.0, before) < 0.0) != (math.copysign(1.0, gap) < 0.0):
                        return True  # as numpy.signbit
                    before = gap
    return False


class _Tableau(typing.NamedTuple):
    a: np.ndarray
    b: np.ndarray
    dense: np.ndarray
    fractions: np.ndarray  # the samples of a step
    powers: np.ndarray
    error: np.ndarray


@functools.lru_cache(maxsize=1)
def _dormand_prince():
    """scipy's RK45 (Dormand-Prince 5(4)): its ``A``, ``B``, the dense output's ``P``, the
    sample fractions of a step and their powers, and the error estimate's ``E``."""
    from scipy.integrate import RK45  # noqa: E402  (scipy.integrate: here only)

    fractions = (np.arange(SUBSAMPLES) + 1.0) / SUBSAMPLES
    return _Tableau(np.array(RK45.A), np.array(RK45.B), np.array(RK45.P), fractions,
                    fractions[None, :] ** np.arange(1, 5)[:, None], np.array(RK45.E))


@dataclasses.dataclass
class _Point:
    """A converged point of a branch."""

    z: np.ndarray
    tangent: np.ndarray
    orbit: _Orbit
    iterations: int
    s: float = 0.0  # arclength from the branch's start


def _newton(shoot, scale, z_pred, z_prev, tangent, ds, phase, first=False):
    """Newton's method on ``(F, phase, arclength) = 0`` from the predictor ``z_pred``; the
    converged :class:`_Point` (its tangent oriented along ``tangent``) or None. The ``first``
    orbit of a branch must contract from the third iteration on only (the Hopf point's
    neighbouring pair of a second bogie slows the first iterations: measured on
    ``manchester``, whose two crossings are 0.5 m/s apart)."""
    n = shoot.n
    f_ref, x_ref = phase
    row = scale.row(tangent)
    z = z_pred.copy()
    last = math.inf
    if shoot.grid is None and not shoot.freeze(z):
        return None
    for iteration in range(1, NEWTON_STEPS + 1):
        orbit = shoot(z)
        if orbit is None:
            return None
        residual = np.concatenate([orbit.end - z[:n], [f_ref @ (z[:n] - x_ref),
                                                       row @ (z - z_prev) - ds]])
        jacobian = np.zeros((n + 2, n + 2))
        jacobian[:n, :n] = orbit.monodromy - np.eye(n)
        jacobian[:n, n] = orbit.d_period
        jacobian[:n, n + 1] = orbit.d_speed
        jacobian[n, :n] = f_ref
        jacobian[n + 1] = row
        try:
            lu = linalg.lu_factor(jacobian, check_finite=False)
        except (ValueError, linalg.LinAlgError):
            return None
        step = -linalg.lu_solve(lu, residual)
        if not np.all(np.isfinite(step)):
            return None
        z = z + step
        size = scale.norm(step)
        if size > 4.0 * max(ds, scale.norm(z_pred - z_prev)) + 1.0:
            return None  # diverging
        if iteration >= (3 if first else 2) and size > CONTRACTION * last:
            return None  # not converging: at a corner, Newton's method cycles
        last = size
        if size < NEWTON_TOL:
            # the tangent: the null vector of (F, phase)'s Jacobian, the last row fixing its
            # length along the old tangent (so it points on along the branch)
            e = np.zeros(n + 2)
            e[-1] = 1.0
            new = linalg.lu_solve(lu, e)
            new /= scale.norm(new)
            return _Point(z=z, tangent=new, orbit=orbit, iterations=iteration)
    return None


def _multipliers(orbit, model, sigma):
    """``(others, trivial)``: the Floquet multipliers other than the trivial one, and the
    trivial one's distance from 1.

    The monodromy in scaled states, ``S^-1 M S``, is reduced by an orthogonal matrix whose
    first column is the orbit's unit velocity ``u``: on an exact orbit ``u`` is an eigenvector
    with eigenvalue 1, so the reduced matrix is block triangular, its corner ``u . M u`` the
    trivial multiplier and its remaining block's eigenvalues the others (at a fold, where a
    second multiplier reaches 1, the two stay apart this way, where the eigenvalues of ``M``
    would split by the square root of its error)."""
    n = sigma.size
    m = orbit.monodromy * (1.0 / sigma)[:, None] * sigma[None, :]
    velocity = model.rhs(orbit.z[:n], np.zeros(len(model.inputs)), orbit.z[n + 1]) / sigma
    q, _ = linalg.qr((velocity / np.linalg.norm(velocity))[:, None])
    reduced = q.T @ m @ q
    return np.linalg.eigvals(reduced[1:, 1:]), float(abs(reduced[0, 0] - 1.0))


def _counts(values):
    """Multipliers outside the unit circle: ``(real above +1, real below -1, complex)``."""
    outside = np.abs(values) > 1.0
    real = np.abs(values.imag) <= REAL_TOL * np.maximum(np.abs(values), 1.0)
    return (int(np.sum(outside & real & (values.real > 0))),
            int(np.sum(outside & real & (values.real < 0))),
            int(np.sum(outside & ~real)))


def _row(branch, point, model, sigma, kind=""):
    """The table row of a converged point."""
    n = sigma.size
    z, orbit = point.z, point.orbit
    others, trivial = _multipliers(orbit, model, sigma)
    amplitudes = [float(a) for a in _amplitudes(point, len(model.lateral))]
    floquet = float(np.max(np.abs(others))) if others.size else 0.0
    row = {"branch": branch, "speed": float(z[n + 1]), "period": float(z[n]),
           "frequency": 1.0 / float(z[n]), "amplitude": amplitudes[0]}
    row.update({f"amplitude_w{k + 1}": a for k, a in enumerate(amplitudes)})
    row.update({"floquet": floquet, "trivial": trivial, "stable": bool(floquet < 1.0),
                "kind": kind})
    return row


def _hopf_start(model, speed, frequency):
    """The start of a branch at a Hopf crossing: ``(sigma, z0, tangent0, phase, period)``.

    The eigenvector ``q`` of the crossing pole ``i w`` of the Jacobian at the centred run (the
    linear model's ``A``), scaled so that ``q[y_w1] = 1 mm`` (real): the first orbit is ``a Re(q
    e^{i w t})``, which starts at ``a Re q`` with velocity ``-a w Im q``."""
    n = len(model.states)
    a = model.state_jacobian(np.zeros(n), np.zeros(len(model.inputs)), speed)[0]
    values, vectors = np.linalg.eig(a)
    omega = 2.0 * math.pi * frequency
    k = int(np.argmin(np.abs(values - 1j * omega)))
    q = vectors[:, k] / vectors[model.lateral[0], k] * 1e-3
    sigma = np.maximum(np.abs(q), 1e-2 * np.abs(q).max())
    period = 2.0 * math.pi / abs(values[k].imag)
    z0 = np.concatenate([np.zeros(n), [period, speed]])
    tangent = np.concatenate([q.real, [0.0, 0.0]])
    return sigma, z0, tangent, (-omega * q.imag, np.zeros(n)), period


def centre_vehicle(vehicle, model):
    """The vehicle whose linear model is ``model``'s linearisation at the centred run (its
    Hopf crossings start the branches): ``vehicle`` itself with uniform geometry; with a
    contact table, its conicity and gravitational stiffness at the centre
    (:meth:`~railss.model.nonlinear.NonlinearWheelRail.centre_parameters`)."""
    centre = model.law.centre_parameters(vehicle.chi_s)
    return vehicle.replace(**centre) if centre else vehicle


def _is_linear(model):
    """True when the equations are linear up to derailment: linear creep, uniform geometry
    and no flange before the wheelset leaves the rail."""
    law = model.law
    no_flange = law.flange_stiffness == 0 or law.flange_clearance >= derailment_limit(model)[0]
    return law.creep_law == "linear" and law.geometry == "uniform" and no_flange


def _fold(shoot, scale, before, after, phase):
    """The fold between two points whose tangents' speed components differ in sign: the
    point where ``dv/ds = 0``, by the secant method on ``dv/ds`` in the arclength from
    ``before``; near a fold ``v = v_f + v'' (s - s_f)^2 / 2``, so the speed's error is
    ``(dv/ds)^2 / (2 |v''|)``. Returns the :class:`_Point` or None."""
    n = shoot.n
    lo, hi = (0.0, before.tangent[n + 1]), (after.s - before.s, after.tangent[n + 1])
    point = None
    for _ in range(8):
        (s0, g0), (s1, g1) = lo, hi
        s = s0 - g0 * (s1 - s0) / (g1 - g0)
        if not s0 < s < s1:
            s = 0.5 * (s0 + s1)
        candidate = _newton(shoot, scale, before.z + s * before.tangent, before.z,
                            before.tangent, s, phase)
        if candidate is None:
            return point
        point = candidate
        point.s = before.s + s
        g = point.tangent[n + 1]
        curvature = abs(g1 - g0) / (s1 - s0)
        if g * g / (2.0 * curvature) < FOLD_TOL:
            return point
        if (g > 0) == (g0 > 0):
            lo = (s, g)
        else:
            hi = (s, g)
    return point


def _amplitudes(point, n_w):
    """Each wheelset's largest ``|y|`` over the orbit of a point [m] (zeros at the Hopf
    start)."""
    if point.orbit is None:
        return np.zeros(n_w)
    return np.abs(point.orbit.samples).max(axis=1)


def _refused(point, previous, step, scale, n_w):
    """Why a converged point is not the next one of the branch, or None.

    A turn of the tangent by more than twice :data:`MAX_TURN` asks for a shorter step, except
    near a wheelset's grazing of its flange (the force is only continuous there, and the branch
    bends sharply), which a step of at most :data:`CORNER_STEP` passes. Any step whose wheelset
    amplitudes change by more than :data:`JUMP` mm per unit of arclength (the orbit spread over
    all states changes its amplitude by about 1 mm per unit) has left for another piece of the
    branch nearby."""
    if previous.orbit is None:
        return None
    if _turn(scale, point.tangent, previous.tangent) > 2.0 * MAX_TURN and step > CORNER_STEP:
        return "turn"
    change = np.abs(_amplitudes(point, n_w) - _amplitudes(previous, n_w)).max() / 1e-3
    return "jump" if change > JUMP * step else None


def _accurate(shoot, model, scale, point, previous, step, phase):
    """The point, converged again on finer grids while its trivial multiplier is further than
    :data:`TRIVIAL_TOL` from 1: an a-posteriori check of the monodromy, whose accuracy the base
    orbit's error control does not govern (a neighbour may follow dynamics the orbit does not
    excite). The grid coarsens again, down to RK45's own, where the check is easily met."""
    for _ in range(3):
        trivial = _multipliers(point.orbit, model, shoot.sigma)[1]
        if trivial <= TRIVIAL_TOL:
            break
        shoot.density *= 2.0
        shoot.regrid(point.orbit, force=True)
        finer = _newton(shoot, scale, point.z, previous.z, previous.tangent, step, phase)
        if finer is None:
            break
        finer.s, finer.iterations, point = point.s, point.iterations, finer
    if trivial < 0.03 * TRIVIAL_TOL and shoot.density > 1.0:
        shoot.density = max(1.0, shoot.density / 1.5)
        shoot.regrid(point.orbit, force=True)
    return point


def _turn(scale, a, b):
    """The angle between two unit tangents [rad]."""
    return math.acos(min(1.0, max(-1.0, scale.dot(a, b))))


def _predict(scale, previous, older, step):
    """The predictor of the next point, ``step`` along the branch from ``previous``: along
    its tangent, bent by the curvature that the change of tangent from ``older`` shows (the
    corrector's first update then shrinks from O(step^2) to O(step^3)), except across a
    corner."""
    z = previous.z + step * previous.tangent
    if older is None or older.orbit is None or _turn(scale, previous.tangent,
                                                     older.tangent) > CURVED:
        return z
    curvature = (previous.tangent - older.tangent) / (previous.s - older.s)
    return z + 0.5 * step * step * curvature


def _branch(shoot, model, scale, start, v_min, v_max, max_points, limit, bar, work=math.inf):
    """Follow one branch from its Hopf start; returns ``(points, kinds, stopped)``."""
    n, n_w = shoot.n, len(model.lateral)
    sigma, z0, tangent0, phase, _ = start
    first = FIRST_AMPLITUDE / 1e-3  # the eigenvector has 1 mm of y_w1
    step = scale.norm(first * tangent0)
    previous = _Point(z=z0, tangent=tangent0 / scale.norm(tangent0), orbit=None, iterations=0)
    points, kinds, counts, older = [], [], None, None
    while True:
        if len(points) >= max_points:
            return points, kinds, f"max points ({max_points})"
        if shoot.evaluations >= work:
            return points, kinds, (f"work limit ({work:.0f} right-hand sides, "
                                   f"max_evaluations)")
        point = _newton(shoot, scale, _predict(scale, previous, older, step), previous.z,
                        previous.tangent, step, phase, first=not points)
        why = "Newton failed" if point is None else _refused(point, previous, step, scale, n_w)
        if why is not None:
            if point is None and shoot.grid is None:  # the grid's own integration failed
                return points, kinds, (f"the integration failed near {previous.z[n + 1]:.4g} "
                                       "m/s")
            if not points:  # a smaller first orbit: a table's conicity may change within it
                if step < 1.01 * SMALLEST_FIRST * scale.norm(first * tangent0):
                    return points, kinds, ("no branch: no periodic orbit near the Hopf point "
                                           f"at {z0[n + 1]:.4g} m/s")
                step *= 0.25
                shoot.grid = None
                continue
            step *= 0.5
            if step < MIN_STEP:
                return points, kinds, (f"step too small near {previous.z[n + 1]:.4g} m/s "
                                       f"({why})")
            continue
        point.s = previous.s + step
        point = _accurate(shoot, model, scale, point, previous, step, phase)
        v = point.z[n + 1]
        amplitudes = _amplitudes(point, n_w)
        if not v_min <= v <= v_max:
            return points, kinds, (f"range end (v_max = {v_max:g} m/s)" if v > v_max
                                   else f"range end (v_min = {v_min:g} m/s)")
        if amplitudes.max() > limit:
            return points, kinds, f"derailment (amplitude beyond {1000 * limit:.1f} mm)"
        if points and (amplitudes[0] < 0.5 * _amplitudes(points[0], n_w)[0]
                       or np.dot(point.z[:n] / sigma, previous.z[:n] / sigma) < 0):
            return points, kinds, f"back to the centred run near {v:.4g} m/s"
        if points and (point.tangent[n + 1] > 0) != (previous.tangent[n + 1] > 0):
            fold = _fold(shoot, scale, previous, point, phase)
            if fold is not None:
                points.append(fold)
                kinds.append("fold")
        new_counts = _counts(_multipliers(point.orbit, model, sigma)[0])
        kind = ""
        if counts is not None and new_counts[1] != counts[1]:
            kind = "period-doubling"
        elif counts is not None and new_counts[2] != counts[2]:
            kind = "torus"
        counts = new_counts
        points.append(point)
        kinds.append(kind)
        bar.update(1)
        phase = (shoot.rate(point.z[:n], v), point.z[:n])
        older, previous = previous, point
        # the next step: longer after an easy point, shorter after a turn beyond MAX_TURN
        if len(points) > 1 and _turn(scale, point.tangent, older.tangent) > MAX_TURN:
            step *= 0.5
        elif point.iterations <= EASY:
            step = min((2.0 if point.iterations < EASY else 1.5) * step, MAX_STEP)
        shoot.regrid(point.orbit)


@dataclasses.dataclass(frozen=True, eq=False)
class LimitCycles(ResultTable):
    """Branches of periodic solutions of the nonlinear vehicle (:func:`limit_cycles`).

    Column access ``cycles["speed"]`` (a copy, ``pandas.Series``) and ``len(cycles)`` work on
    the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns, one row per point, branch by branch in the order of continuation: ``branch``
    (0, 1 ..: the Hopf crossings that start them, by speed), ``speed`` [m/s], ``period`` [s],
    ``frequency`` [Hz], ``amplitude`` [m] (the largest ``|y_w1|`` over one period),
    ``amplitude_w1`` .. [m] (each wheelset's), ``floquet`` [-] (the largest modulus of the
    Floquet multipliers other than the trivial one), ``trivial`` [-] (the trivial multiplier's
    distance from 1: 0 on an exact orbit), ``stable`` (every multiplier but the trivial one
    inside the unit circle), ``kind``: ``"hopf"`` (the branch's start: amplitude 0 at the
    crossing speed), ``"fold"`` (the speed turns back: located to 5e-3 m/s), ``"period-doubling"``
    or ``"torus"`` (a real multiplier leaves the unit circle at -1, a complex pair elsewhere
    than at +1: the first point after), else ``""``. A Hopf point is stable as its branch's
    first cycle, a fold as its stable side (its own multiplier is at +1).

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    v_min, v_max : float
        The speed range [m/s].
    creep_law, friction, flange_clearance, flange_stiffness, geometry
        The wheel-rail settings (docs/nonlinear.md "Settings"); ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m].
    linear_speed : float or None
        The linear critical speed of the centred run [m/s]: the lowest crossing into
        instability in the range of the nonlinear model's linearisation there
        (:func:`centre_vehicle`). It is the vehicle's own linear critical speed with uniform
        geometry; with a contact table it is that of the table's conicity at the centre (for
        ``manchester`` 0.111, against the 0.177 at 3 mm of its linear model: 90.0 against
        77.4 m/s).
    status : str
        ``"found"``, or :data:`NO_BRANCH` (``"no branch found"``) with an empty table.
    stopped : tuple of str
        Why each branch's continuation stopped (``"range end ..."``, ``"derailment ..."``,
        ``"max points ..."``, ``"back to the centred run ..."``, ``"step too small ..."``), or,
        with no branch, why there is none.
    hopf : tuple of str
        Each branch's Hopf bifurcation: ``"subcritical"`` (its first cycles lie where the
        centred run is stable) or ``"supercritical"``.
    evaluations : int
        Evaluations of the right-hand side (each of many states at once).
    """

    vehicle: str
    v_min: float
    v_max: float
    creep_law: str
    friction: float
    flange_clearance: float
    flange_stiffness: float
    geometry: str
    linear_speed: float | None
    status: str
    stopped: tuple = ()
    hopf: tuple = ()
    evaluations: int = 0
    states: np.ndarray = dataclasses.field(default=None, repr=False)
    source: object = dataclasses.field(default=None, repr=False)
    settings: dict = dataclasses.field(default=None, repr=False)
    CONTEXT = ("vehicle", "v_min", "v_max", "creep_law", "friction", "flange_clearance",
               "flange_stiffness", "geometry", "linear_speed")
    #: The units of the columns.
    UNITS = {"speed": "m/s", "period": "s", "frequency": "Hz", "amplitude": "m",
             "floquet": "-", "trivial": "-"}

    def orbit(self, i):
        """The periodic solution of row ``i`` over one period, from its initial state, by
        :func:`railss.simulate_nonlinear` at tight tolerances.

        Parameters
        ----------
        i : int
            A row of the table.

        Returns
        -------
        control.TimeResponseData
            Its states and outputs (the guiding forces ``Y_1 ..`` [N] included), sampled
            256 times per period; a Hopf point's orbit is the centred run.
        """
        i = _validate.count(i, "i", minimum=0)
        if i >= len(self.table):
            raise ValueError(f"i must be a row of the table, 0 .. {len(self.table) - 1}, "
                             f"got {i}")
        row = self.table.iloc[i]
        period = float(row["period"])
        return simulate_nonlinear(self.source, float(row["speed"]), None, period,
                                  initial_state=self.states[i], dt=period / SAMPLES,
                                  rtol=ORBIT_RTOL, atol=ATOL, method="DOP853", **self.settings)

    @property
    def lowest_stable_speed(self):
        """The lowest speed of a stable cycle on the branches [m/s] (the nonlinear critical
        speed, :func:`railss.nonlinear_critical_speed`), None with no stable cycle."""
        stable = self.table[self.table["stable"]]
        return float(stable["speed"].min()) if len(stable) else None

    def to_dict(self):
        """The branches in brief, JSON-ready (NaN and infinity as None): the context, the
        status, the lowest stable speed [m/s] and per branch its Hopf speed [m/s] and kind,
        points, folds' speeds [m/s] and why it stopped."""
        def plain(value):
            if isinstance(value, (float, np.floating)):
                return float(value) if math.isfinite(value) else None
            return value

        branches = []
        for k, (branch, rows) in enumerate(self.table.groupby("branch", sort=True)):
            folds = rows[rows["kind"] == "fold"]["speed"]
            branches.append({"branch": int(branch), "hopf_speed": float(rows["speed"].iloc[0]),
                             "hopf": self.hopf[k] if k < len(self.hopf) else None,
                             "points": len(rows), "folds": [float(v) for v in folds],
                             "stopped": self.stopped[k] if k < len(self.stopped) else None})
        return {**{key: plain(getattr(self, key)) for key in self.CONTEXT},
                "status": self.status, "lowest_stable_speed": self.lowest_stable_speed,
                "branches": branches, "stopped": list(self.stopped)}

    def summary(self):
        """The branches in words, one line each."""
        if self.status == NO_BRANCH:
            return "; ".join(self.stopped)
        lines = []
        for entry in self.to_dict()["branches"]:
            folds = entry["folds"]
            lines.append(
                f"branch {entry['branch']}: {entry['hopf'] or ''} Hopf at "
                f"{entry['hopf_speed']:.2f} m/s, {entry['points']} points"
                + (f", folds at {', '.join(f'{v:.2f}' for v in folds)} m/s" if folds else "")
                + f"; {entry['stopped']}")
        lowest = self.lowest_stable_speed
        lines.append("lowest stable cycle: " + (f"{lowest:.2f} m/s ({lowest * 3.6:.1f} km/h)"
                                                if lowest is not None else "none"))
        return "\n".join(lines)

    def plot(self, **kwargs):
        """The bifurcation diagram, :func:`railss.hunting_plot.bifurcation_plot`; returns its
        Figure."""
        from ..hunting_plot import bifurcation_plot

        return bifurcation_plot(self, **kwargs)


#: The branches :func:`limit_cycles` follows.
BRANCHES = ("all", "critical")


def limit_cycles(vehicle, v_min=None, v_max=None, *, branches="all", max_points=None,
                 max_evaluations=None, progress=False, **wheel_rail):
    """Branches of periodic solutions (limit cycles) of the nonlinear vehicle on a perfect
    track, continued in speed from the Hopf crossings of the linear model (docs/limit_cycles.md).

    Each branch starts at a crossing of :func:`railss.hopf_crossings` with the orbit of its
    eigenvector at 0.2 mm of ``y_w1``. Periodic orbits by single shooting with a phase
    condition, the monodromy by central differences of neighbouring trajectories integrated
    with the orbit; pseudo-arclength continuation in ``(x0, T, v)`` with step control, through
    folds (each located to 5e-3 m/s) and where a wheelset starts to touch its flange; Floquet
    multipliers from the monodromy.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v_min, v_max : float, optional
        The speed range [m/s] (default ``railss.defaults["critical_speed.v_min"]``,
        ``["critical_speed.v_max"]``): the Hopf crossings in it start branches, and a branch
        stops where it leaves it.
    branches : {"all", "critical"}
        Start at every Hopf crossing in the range, or only at the linear critical speed's
        (the lowest crossing into instability).
    max_points : int, optional
        Points at most per branch; default ``defaults["limit_cycles.max_points"]`` (200).
    max_evaluations : int, optional
        Stop once the branches have taken this many right-hand sides (each of 73 states for a
        coach; the seed coach's branch takes 440 000, about 30 s), a bound on the work that
        does not depend on the machine; default none. A contact table's steep pieces cost
        many more per point (docs/limit_cycles.md "Speed").
    progress : bool or None
        A progress bar over the points (True, False, None: on a terminal).
    **wheel_rail
        ``friction``, ``creep_law``, ``geometry``, ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m]: the vehicle file's ``[wheel_rail]``, overridden by these.

    Returns
    -------
    LimitCycles
        The points, ``status`` ``"found"`` or ``"no branch found"`` (no Hopf crossing in the
        range, or equations that are linear up to derailment: linear creep, uniform geometry
        and no flange in reach, where cycles are not isolated), and why each branch stopped
        (``stopped``).

    Examples
    --------
    >>> from railss.hunting import limit_cycles
    >>> cycles = limit_cycles("seed", 50.0, 70.0, friction=0.3, creep_law="linear",
    ...                       flange_clearance=float("inf"), flange_stiffness=1.46e7)
    >>> cycles.status, len(cycles)
    ('no branch found', 0)
    """
    source = vehicle
    vehicle = load_vehicle(vehicle)
    v_min = defaults["critical_speed.v_min"] if v_min is None else v_min
    v_max = defaults["critical_speed.v_max"] if v_max is None else v_max
    v_min, v_max = _validate.speed_range(v_min, v_max)
    if branches not in BRANCHES:
        raise ValueError(f"branches must be one of {', '.join(map(repr, BRANCHES))}, got "
                         f"{_validate.show(branches)}{_validate.suggest(str(branches), BRANCHES)}")
    max_points = _validate.count(defaults["limit_cycles.max_points"] if max_points is None
                                 else max_points, "max_points")
    work = math.inf if max_evaluations is None else _validate.count(max_evaluations,
                                                                    "max_evaluations")
    if progress not in (True, False, None):
        raise ValueError(f"progress must be True, False or None, got {progress!r}")
    model = nonlinear_model_of(vehicle, wheel_rail)
    law = model.law
    n, n_w = len(model.states), len(model.lateral)
    # the Hopf points of the nonlinear model's own centred run: a contact table's conicity at
    # the centre, not the vehicle's (an equivalent conicity at some amplitude)
    crossings = hopf_crossings(centre_vehicle(vehicle, model), v_min, v_max).to_pandas()
    rising = crossings[crossings["direction"] > 0]
    linear_speed = float(rising["speed"].iloc[0]) if len(rising) else None
    hopf = crossings[crossings["kind"] == "hopf"]
    if branches == "critical":
        hopf = hopf[hopf["speed"] == linear_speed]
    context = dict(vehicle=vehicle.name, v_min=v_min, v_max=v_max, creep_law=law.creep_law,
                   friction=law.friction, flange_clearance=law.flange_clearance,
                   flange_stiffness=law.flange_stiffness, geometry=law.geometry,
                   linear_speed=linear_speed, source=vehicle if isinstance(source, str)
                   else source, settings=dict(wheel_rail))
    columns = CYCLE_COLUMNS + [f"amplitude_w{k + 1}" for k in range(n_w)] + _TAIL_COLUMNS
    why = None
    if not len(hopf):
        why = (f"no Hopf crossing in {v_min:g} .. {v_max:g} m/s" if branches == "all" else
               f"no crossing into instability in {v_min:g} .. {v_max:g} m/s")
    elif _is_linear(model):
        why = ("the equations are linear (linear creep, uniform geometry, no flange in reach):"
               " their periodic orbits are not isolated")
    if why is not None:
        return LimitCycles(_table([], columns), status=NO_BRANCH,
                           stopped=(f"{NO_BRANCH}: {why}",), states=np.zeros((0, n)), **context)
    limit = derailment_limit(model)[0]
    rows, states, stopped, kinds, shoot = [], [], [], [], None
    bar = _progress.progress_bar(desc="limit cycles", progress=progress, unit="point")
    try:
        for branch, crossing in enumerate(hopf.itertuples()):
            start = _hopf_start(model, crossing.speed, crossing.frequency)
            sigma, z0, _, _, period = start
            if shoot is None:
                shoot = _Shooting(model, sigma)
            shoot.sigma, shoot.grid = sigma, None
            points, point_kinds, why = _branch(shoot, model, _Scale(sigma, period), start,
                                               v_min, v_max, max_points, limit, bar, work)
            stopped.append(why)
            if not points:
                continue
            first = _row(branch, points[0], model, sigma)
            side = (first["speed"] - crossing.speed) * crossing.direction
            kinds.append("subcritical" if side < 0 else "supercritical")
            branch_rows = [_hopf_row(branch, crossing, period, first, n_w, model)]
            states.append(np.zeros(n))
            for point, kind in zip(points, point_kinds):
                branch_rows.append(_row(branch, point, model, sigma, kind))
                states.append(point.z[:n])
            _fold_stability(branch_rows)
            rows.extend(branch_rows)
    finally:
        bar.close()
    return LimitCycles(_table(rows, columns), status="found" if rows else NO_BRANCH,
                       stopped=tuple(stopped), hopf=tuple(kinds),
                       evaluations=shoot.evaluations if shoot is not None else 0,
                       states=np.array(states).reshape(-1, n), **context)


def _table(rows, columns):
    """The table of rows (dicts), its columns typed (also when empty)."""
    types = {column: float for column in columns}
    types.update(branch=int, stable=bool, kind=object)
    if not rows:
        return pd.DataFrame({c: pd.Series(dtype=types[c]) for c in columns})
    return pd.DataFrame(rows, columns=columns).astype(types)


def _hopf_row(branch, crossing, period, first, n_w, model):
    """The row of a branch's Hopf point: amplitude 0 at the crossing speed; its multipliers
    are the centred run's ``exp(s T)``, the crossing pair's at 1 (the trivial one and its
    partner); stable as the branch's first cycle."""
    a = model.state_jacobian(np.zeros(len(model.states)), np.zeros(len(model.inputs)),
                             crossing.speed)[0]
    values = np.exp(np.linalg.eigvals(a) * period)
    order = np.argsort(np.abs(values - 1.0))
    row = {"branch": branch, "speed": float(crossing.speed), "period": period,
           "frequency": 1.0 / period, "amplitude": 0.0}
    row.update({f"amplitude_w{k + 1}": 0.0 for k in range(n_w)})
    row.update({"floquet": float(np.max(np.abs(values[order[1:]]))),
                "trivial": float(abs(values[order[0]] - 1.0)), "stable": first["stable"],
                "kind": "hopf"})
    return row


def _fold_stability(rows):
    """A fold is the end of a stable part of its branch when a neighbour is stable: its own
    multiplier at +1 is neither in nor out."""
    for k, row in enumerate(rows):
        if row["kind"] == "fold":
            row["stable"] = any(rows[j]["stable"] for j in (k - 1, k + 1)
                                if 0 <= j < len(rows) and rows[j]["kind"] not in ("hopf", "fold"))
