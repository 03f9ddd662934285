"""Limit cycles of the nonlinear vehicle: periodic solutions by shooting, continued in speed
from the linear model's Hopf crossings (docs/limit_cycles.md).

A periodic solution ``x(t + T) = x(t)`` of ``x' = f(x, 0, v)`` (a perfect track) is a zero of

    F(x0, T, v) = phi(T, x0; v) - x0

(``phi`` the flow) with a phase condition ``f_ref . (x0 - x_ref) = 0`` (the orbit's start on the
hyperplane through the previous orbit's start, normal to its velocity there). Pseudo-arclength
continuation adds ``tau . (z - z_prev) = ds`` for ``z = (x0, T, v)`` and the branch's unit
tangent ``tau`` (in the metric of :class:`_Scale`), and solves the ``N + 2`` equations by
Newton's method. The Jacobian's block ``d phi / d x0`` is the monodromy matrix, whose
eigenvalues, less the trivial one (``f(x0)`` is an eigenvector with eigenvalue 1), are the
Floquet multipliers.

The monodromy comes from finite differences of ``N + 1`` neighbouring trajectories integrated
with the orbit in one ``solve_ivp`` call: the model's right-hand side takes many states at once,
so the ``N + 2`` trajectories cost about 1.6 times one, and the shared steps make the
differences those of one discrete map, consistent with the residual Newton drives to zero
(docs/limit_cycles.md "Method" gives the measurements against the variational equations).
"""

import dataclasses
import functools
import math
import typing

import numpy as np
import pandas as pd
from scipy import linalg

from .. import _progress, _validate
from ..config import defaults
from ..model.nonlinear_system import nonlinear_model_of
from ..response import simulate_nonlinear
from ..stability import hopf_crossings
from ..vehicle_file import load_vehicle
from .._results import ResultTable

__all__ = ["LimitCycles", "limit_cycles", "CYCLE_COLUMNS", "NO_BRANCH"]

#: The status of a result with no branch.
NO_BRANCH = "no branch found"

#: The columns of :class:`LimitCycles` (``amplitude_w1 ..`` as many as the wheelsets).
CYCLE_COLUMNS = ["branch", "speed", "period", "frequency", "amplitude"]
_TAIL_COLUMNS = ["floquet", "trivial", "stable", "kind"]

#: Amplitude of ``y_w1`` of the first orbit of a branch [m]: small enough that the orbit is
#: the Hopf eigenvector's, large enough that the shooting is well conditioned.
FIRST_AMPLITUDE = 2e-4
#: Largest and smallest pseudo-arclength step (in the metric of _Scale: about 1 mm of
#: amplitude or 1 m/s of speed per unit).
MAX_STEP = 4.0
MIN_STEP = 1e-3
#: Newton's method on one point: at most this many iterations; converged when the scaled
#: update is below NEWTON_TOL.
NEWTON_STEPS = 7
NEWTON_TOL = 1e-7
#: From the second iteration on, each update must be below this share of the one before
#: (where the flange's kink is near the orbit, Newton's method may cycle instead).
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
#: solve_ivp on the orbit and its neighbours: the method and tolerances. DOP853 takes the
#: steps its stability needs (the fastest creep pole) and is accurate far beyond them.
METHOD = "RK45"
RTOL = 1e-7
#: ... and within GRAZING [m] of a wheelset's grazing of its flange, where the contact lasts a
#: few steps and the monodromy changes like the square root of the penetration.
RTOL_GRAZING = 1e-8
GRAZING = 2e-5
ATOL = 1e-13
#: The longest step times the fastest pole's modulus: inside Dormand-Prince's stability
#: region (-3.3 on the real axis).
STABILITY = 2.5
#: The grid of a point's integrations stays for the next point while its largest error
#: estimate is below REGRID times the tolerance and the median above REGRID^-5 of it.
REGRID = 3.0
#: Relative step of the central differences of the monodromy, d phi/dT and d phi/dv: their
#: error is O(FD_STEP^2) against the rounding's 1e-13 / FD_STEP (measured).
FD_STEP = 1e-5
#: Samples of the orbit per step, for its amplitude (Dormand-Prince's dense output).
SUBSAMPLES = 8
#: Samples per period of :meth:`LimitCycles.orbit`.
SAMPLES = 256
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
        self.rtol = RTOL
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
                                 method="RK45", rtol=self.rtol, atol=ATOL,
                                 max_step=self._stable_step(x0, v))
        self.evaluations += solution.nfev
        if solution.status != 0 or not np.all(np.isfinite(solution.y)):
            return False
        self.grid = np.diff(solution.t) / period
        return True

    def _stable_step(self, x0, v):
        """The longest step [s] inside the Dormand-Prince stability region for the fastest
        pole of the Jacobian at the centred run and at ``x0``: the base orbit's error control
        does not see the fast creep and damper modes, which only the neighbours excite."""
        n = self.n
        radius = max(np.abs(np.linalg.eigvals(self.model.state_jacobian(x, self.eta, v)[0])).max()
                     for x in (np.zeros(n), x0))
        return STABILITY / radius

    def regrid(self, orbit):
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
        errors = np.sqrt(np.mean((vectors / (ATOL + self.rtol * orbit.peak)) ** 2, axis=1))
        if whole.any():  # a step shortened to meet a flange says nothing of its length
            starts, lengths, errors = starts[whole], lengths[whole], errors[whole]
        if errors.max() <= REGRID and np.median(errors) >= REGRID ** -5:
            return
        factor = np.clip(0.9 * np.maximum(errors, 1e-12) ** -0.2, 0.2, 10.0)
        wanted = np.minimum(lengths * factor, self._stable_step(orbit.z[:n], v) / period)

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
        """The :class:`_Orbit` at ``z`` on the frozen grid, or None where it fails."""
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
        t = 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            stages[6] = self.rate(x, speeds)
            self.evaluations += 1
            for fraction in self.grid:
                h = fraction * periods
                left, fresh = np.ones(columns), False  # the share of the step still to go
                while left[0] > 1e-12:
                    x_new = self._step(x, h * left, speeds, stages)
                    # the base orbit's lateral displacements inside the step (dense output)
                    inside = x[lateral, 0][:, None] + (h[0] * left[0]) * (
                        stages[:, lateral, 0].T @ tableau.dense) @ tableau.powers
                    split = self._contact(x[lateral, 0], inside, fresh)
                    done = 1.0
                    if split is not None:  # end the step where the orbit meets a flange
                        x_new, done = self._to_flange(x, h * left, speeds, stages, split)
                        inside = x[lateral, 0][:, None] + (h[0] * left * done)[0] * (
                            stages[:, lateral, 0].T @ tableau.dense) @ tableau.powers
                    length = (h[0] * left[0] * done if split is None
                              else h[0] * left[0] * done[0])
                    samples.append(inside)
                    errors.append((t, length / period,
                                   length * (tableau.error @ stages[:, :, 0]),
                                   split is None and not fresh))
                    peak = np.maximum(peak, np.abs(x_new[:, 0]))
                    t += length / period
                    x = x_new
                    left = left * (1.0 - done)
                    fresh = split is not None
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
        stages[0] = stages[6]
        flat = stages.reshape(7, -1)
        for s in range(1, 6):
            dx = (tableau.a[s, :s] @ flat[:s]).reshape(x.shape)
            stages[s] = self.rate(x + dx * h, speeds)
        x_new = x + (tableau.b @ flat[:6]).reshape(x.shape) * h
        stages[6] = self.rate(x_new, speeds)
        self.evaluations += 6
        return x_new

    def _contact(self, y0, inside, fresh):
        """Where the base orbit first meets a flange (``|y_wi| = y_f``) in a step, from the
        wheelsets' displacements ``y0`` at its start and ``inside`` it (dense output, at the
        fractions of :data:`SUBSAMPLES`): ``(fraction of the step, wheelset, side)``, or None.
        ``fresh``: the step starts on a flange (the previous one ended there)."""
        if not self.flange:
            return None
        clearance = self.model.law.flange_clearance
        y = np.abs(np.hstack([y0[:, None], inside]))
        if fresh:  # the wheelset that ended the last step on its flange starts on the side
            on = np.abs(y[:, 0] - clearance) < 1e-9 * clearance  # it goes to
            y[on, 0] = y[on, 1]
        outside = y > clearance
        change = outside[:, :-1] != outside[:, 1:]
        if not change.any():
            return None
        first = int(np.nonzero(change.any(axis=0))[0][0])
        low, high = first / SUBSAMPLES, (first + 1) / SUBSAMPLES
        roots = []
        for wheelset in np.nonzero(change[:, first])[0]:
            # the side of the flange: the sign of y where the wheelset is beyond it
            beyond = first if outside[wheelset, first] else first + 1
            side = 1.0 if (y0[wheelset] if beyond == 0 else inside[wheelset, beyond - 1]) > 0 \
                else -1.0
            # side y(s) - y_f = 0 on the step's quartic dense output, from the samples
            values = np.concatenate([[y0[wheelset]], inside[wheelset]])
            roots.append((self._root(values, low, high, side, clearance), int(wheelset), side))
        split = min(roots)
        return split if 1e-9 < split[0] < 1.0 - 1e-9 else None

    @staticmethod
    def _root(values, low, high, side, clearance):
        """The fraction in ``[low, high]`` where the quartic through the samples ``values``
        (at the fractions ``0, 1/S .. 1``) meets ``side y = clearance``."""
        fractions = np.arange(values.size) / SUBSAMPLES
        coefficients = np.polyfit(fractions, side * values - clearance, 4)
        found = np.roots(coefficients)
        found = found[np.abs(found.imag) < 1e-9].real
        found = found[(found >= low - 1e-9) & (found <= high + 1e-9)]
        return float(found.min()) if found.size else 0.5 * (low + high)

    def _to_flange(self, x, h, speeds, stages, split):
        """The step of every column to its own meeting with the flange that the base orbit
        meets at ``split = (fraction, wheelset, side)``: ``(x, fractions)``, the stages
        rewritten for that step.

        Each column ends its step where it meets the flange (Newton's method on its dense
        output: the shortened step ends within about 1e-12 m of the flange), not where the base
        orbit does: a Runge-Kutta step across the kink errs by ``O(h dJ dt)`` for a kink ``dt``
        inside it, so a split shared by all columns would put an ``O(h)`` error into the
        finite differences of the monodromy (measured: 5e-4 in ``M f - f``, against 1e-8)."""
        fraction, wheelset, side = split
        row = self.model.lateral[wheelset]
        clearance = self.model.law.flange_clearance
        q = stages[:, row, :].T @ _dormand_prince().dense  # (columns, 4)
        y0 = x[row]
        s = np.full(x.shape[1], fraction)
        exponents = np.arange(1, 5)
        for _ in range(4):
            gap = side * (y0 + h * np.sum(q * s[:, None] ** exponents, axis=1)) - clearance
            slope = side * h * np.sum(q * exponents * s[:, None] ** (exponents - 1), axis=1)
            s = s - gap / slope
        # a neighbour that does not meet the flange in this step (the base orbit grazes it)
        # ends where the base orbit does, as on a plain grid
        missed = ~((np.abs(gap) < 1e-12 * clearance) & (s >= 0.0) & (s <= 1.0))
        s[missed] = s[0]
        stages[6] = stages[0]  # the rates at the step's start
        return self._step(x, h * s, speeds, stages), s


class _Tableau(typing.NamedTuple):
    a: np.ndarray
    b: np.ndarray
    dense: np.ndarray
    powers: np.ndarray
    error: np.ndarray


@functools.lru_cache(maxsize=1)
def _dormand_prince():
    """scipy's RK45 (Dormand-Prince 5(4)): its ``A``, ``B``, the dense output's ``P``, the
    powers of the sample fractions of a step and the error estimate's ``E``."""
    from scipy.integrate import RK45  # noqa: E402  (scipy.integrate: here only)

    fractions = (np.arange(SUBSAMPLES) + 1.0) / SUBSAMPLES
    return _Tableau(np.array(RK45.A), np.array(RK45.B), np.array(RK45.P),
                    fractions[None, :] ** np.arange(1, 5)[:, None], np.array(RK45.E))


@dataclasses.dataclass
class _Point:
    """A converged point of a branch."""

    z: np.ndarray
    tangent: np.ndarray
    orbit: _Orbit
    iterations: int
    s: float = 0.0  # arclength from the branch's start


def _newton(shoot, scale, z_pred, z_prev, tangent, ds, phase):
    """Newton's method on ``(F, phase, arclength) = 0`` from the predictor ``z_pred``; the
    converged :class:`_Point` (its tangent oriented along ``tangent``) or None."""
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
        if iteration >= 2 and size > CONTRACTION * last:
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
    amplitudes = [float(a) for a in np.abs(orbit.samples).max(axis=1)]
    floquet = float(np.max(np.abs(others))) if others.size else 0.0
    row = {"branch": branch, "speed": float(z[n + 1]), "period": float(z[n]),
           "frequency": 1.0 / float(z[n]), "amplitude": amplitudes[0]}
    row.update({f"amplitude_w{k + 1}": a for k, a in enumerate(amplitudes)})
    row.update({"floquet": floquet, "trivial": trivial, "stable": bool(floquet < 1.0),
                "kind": kind})
    return row, _counts(others)


def _hopf_start(model, speed, frequency, shooting_scale=None):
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


def _derailment_limit(model):
    """The amplitude [m] beyond which a wheelset has left the rail, as
    :func:`railss.simulate_nonlinear` says (docs/nonlinear.md "Simulation")."""
    from ..response import _NO_RAIL  # noqa: E402  (the one definition of no rail in reach)

    clearance = model.law.flange_clearance
    margin = _validate.number(defaults["nonlinear.derailment"],
                              'defaults["nonlinear.derailment"]', "m", positive=True)
    return min(clearance + margin, _NO_RAIL) if math.isfinite(clearance) else _NO_RAIL


def _is_linear(model):
    """True when the equations are linear up to derailment: linear creep, uniform geometry
    and no flange before the wheelset leaves the rail."""
    law = model.law
    no_flange = law.flange_stiffness == 0 or law.flange_clearance >= _derailment_limit(model)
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


def _grazing(model, point, older=None, step=0.0):
    """True when a wheelset of the point's orbit is within :data:`GRAZING` of grazing its
    flange, or, given the point before and the next step, may be by the next point (its
    amplitude extrapolated)."""
    clearance = model.law.flange_clearance
    if not math.isfinite(clearance) or point.orbit is None:
        return False
    n_w = len(model.lateral)
    gap = _amplitudes(point, n_w) - clearance
    if older is not None and older.orbit is not None and point.s > older.s:
        ahead = gap + step * (gap - (_amplitudes(older, n_w) - clearance)) / (point.s - older.s)
        if np.any(np.signbit(ahead) != np.signbit(gap)) or np.any(np.abs(ahead) < GRAZING):
            return True
    return bool(np.any(np.abs(gap) < GRAZING))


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


def _branch(shoot, model, scale, start, v_min, v_max, max_points, limit, bar):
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
        point = _newton(shoot, scale, _predict(scale, previous, older, step), previous.z,
                        previous.tangent, step, phase)
        why = "Newton failed" if point is None else _refused(point, previous, step, scale, n_w)
        if why is not None:
            if point is None and shoot.grid is None:  # the grid's own integration failed
                return points, kinds, (f"the integration failed near {previous.z[n + 1]:.4g} "
                                       "m/s")
            if not points:
                return points, kinds, ("no branch: no periodic orbit near the Hopf point at "
                                       f"{z0[n + 1]:.4g} m/s")
            step *= 0.5
            if step < MIN_STEP:
                return points, kinds, (f"step too small near {previous.z[n + 1]:.4g} m/s "
                                       f"({why})")
            continue
        point.s = previous.s + step
        if shoot.rtol != RTOL_GRAZING and _grazing(model, point):
            # a grazing orbit found on the coarser grid: converged again on the finer one
            shoot.rtol = RTOL_GRAZING
            shoot.regrid(point.orbit)
            polished = _newton(shoot, scale, point.z, previous.z, previous.tangent, step, phase)
            if polished is None:
                step *= 0.5
                continue
            polished.s, point = point.s, polished
        v = point.z[n + 1]
        amplitudes = _amplitudes(point, n_w)
        if not v_min <= v <= v_max:
            return points, kinds, f"range end ({v_min:g} or {v_max:g} m/s)"
        if amplitudes.max() > limit:
            return points, kinds, f"derailment (amplitude beyond {1000 * limit:.1f} mm)"
        if points and (amplitudes[0] < 0.5 * FIRST_AMPLITUDE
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
        shoot.rtol = RTOL_GRAZING if _grazing(model, previous, older, step) else RTOL
        shoot.regrid(point.orbit)


@dataclasses.dataclass(frozen=True, eq=False)
class LimitCycles(ResultTable):
    """Branches of periodic solutions of the nonlinear vehicle (:func:`limit_cycles`).

    Column access ``cycles["speed"]`` (a copy, ``pandas.Series``) and ``len(cycles)`` work on
    the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns, one row per point, branch by branch in the order of continuation: ``branch``
    (0, 1 ..: the Hopf crossings in the range by speed), ``speed`` [m/s], ``period`` [s],
    ``frequency`` [Hz], ``amplitude`` [m] (the largest ``|y_w1|`` over one period),
    ``amplitude_w1`` .. [m] (each wheelset's), ``floquet`` [-] (the largest modulus of the
    Floquet multipliers other than the trivial one), ``trivial`` [-] (``|M u - u|`` for the
    orbit's unit velocity ``u``: 0 on an exact orbit), ``stable`` (every multiplier but the
    trivial one inside the unit circle), ``kind``: ``"hopf"`` (the branch's start, amplitude
    0), ``"fold"`` (the speed turns back), ``"period-doubling"`` or ``"torus"`` (a real
    multiplier leaves the unit circle at -1, a complex pair elsewhere: the first point after),
    else ``""``.

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    v_min, v_max : float
        The speed range [m/s].
    creep_law, friction, flange_clearance, flange_stiffness, geometry
        The wheel-rail settings (docs/nonlinear.md "Settings").
    status : str
        ``"found"``, or :data:`NO_BRANCH` (``"no branch found"``), with an empty table.
    stopped : tuple of str
        Why each branch's continuation stopped (range end, derailment, max points, a step too
        small, back to the centred run), or, with no branch, why there is none.
    linear_speed : float or None
        The linear critical speed [m/s] (the lowest crossing into instability in the range).
    evaluations : int
        Right-hand-side evaluations (of many states at once).
    """

    vehicle: str
    v_min: float
    v_max: float
    creep_law: str
    friction: float
    flange_clearance: float
    flange_stiffness: float
    geometry: str
    status: str
    stopped: tuple = ()
    linear_speed: float | None = None
    evaluations: int = 0
    states: np.ndarray = dataclasses.field(default=None, repr=False)
    settings: dict = dataclasses.field(default=None, repr=False)
    source: object = dataclasses.field(default=None, repr=False)
    CONTEXT = ("vehicle", "creep_law", "friction", "flange_clearance", "flange_stiffness",
               "geometry")

    def orbit(self, i):
        """The periodic solution of row ``i`` over one period, by :func:`railss.simulate_nonlinear`
        from its initial state (tight tolerances): a ``control.TimeResponseData`` with its
        states and outputs (the guiding forces ``Y_1 ..`` included)."""
        i = _validate.count(i, "i", minimum=0)
        if i >= len(self.table):
            raise ValueError(f"i must be a row of the table (0 .. {len(self.table) - 1}), got {i}")
        row = self.table.iloc[i]
        period = float(row["period"])
        return simulate_nonlinear(self.source, float(row["speed"]), None, period,
                                  initial_state=self.states[i], dt=period / SAMPLES,
                                  rtol=RTOL, atol=ATOL, method=METHOD, **self.settings)

    def plot(self, **kwargs):
        """The bifurcation diagram, :func:`railss.hunting_plot.bifurcation_plot`; returns its
        Figure."""
        from ..hunting_plot import bifurcation_plot

        return bifurcation_plot(self, **kwargs)


def limit_cycles(vehicle, v_min=None, v_max=None, *, max_points=200, progress=False,
                 **wheel_rail):
    """Branches of periodic solutions (limit cycles) of the nonlinear vehicle on a perfect
    track, continued in speed from every Hopf crossing of the linear model in the range
    (docs/limit_cycles.md).

    Each branch starts at a crossing of :func:`railss.hopf_crossings` with the orbit of its
    eigenvector at 0.2 mm of ``y_w1``; periodic orbits by single shooting with a phase
    condition, the monodromy by finite differences of neighbouring trajectories integrated
    with the orbit; pseudo-arclength continuation in ``(x0, T, v)`` with step control, through
    folds (each located to 1e-3 m/s) and through the flange's kink; Floquet multipliers from
    the monodromy.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v_min, v_max : float, optional
        The speed range [m/s] (default ``railss.defaults["critical_speed.v_min"]``,
        ``["critical_speed.v_max"]``): the Hopf crossings in it start branches, and a branch
        stops where it leaves it.
    max_points : int
        Points at most per branch.
    progress : bool or None
        A progress bar over the points (True, False, None: on a terminal).
    **wheel_rail
        ``friction``, ``creep_law``, ``geometry``, ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m]: the vehicle file's ``[wheel_rail]``, overridden by these.

    Returns
    -------
    LimitCycles
        The points, with ``status`` ``"found"`` or ``"no branch found"`` (no Hopf crossing in
        the range, or equations that are linear up to derailment: linear creep, uniform
        geometry and no flange in reach), and why each branch stopped (``stopped``).
    """
    source = vehicle
    vehicle = load_vehicle(vehicle)
    v_min = defaults["critical_speed.v_min"] if v_min is None else v_min
    v_max = defaults["critical_speed.v_max"] if v_max is None else v_max
    v_min, v_max = _validate.speed_range(v_min, v_max)
    max_points = _validate.count(max_points, "max_points")
    if progress not in (True, False, None):
        raise ValueError(f"progress must be True, False or None, got {progress!r}")
    model = nonlinear_model_of(vehicle, wheel_rail)
    law = model.law
    context = dict(vehicle=vehicle.name, v_min=v_min, v_max=v_max, creep_law=law.creep_law,
                   friction=law.friction, flange_clearance=law.flange_clearance,
                   flange_stiffness=law.flange_stiffness, geometry=law.geometry,
                   settings=dict(wheel_rail), source=source if not isinstance(source, str)
                   else vehicle)
    crossings = hopf_crossings(vehicle, v_min, v_max).to_pandas()
    rising = crossings[crossings["direction"] > 0]
    linear_speed = float(rising["speed"].iloc[0]) if len(rising) else None
    hopf = crossings[crossings["kind"] == "hopf"]
    n_w = len(model.lateral)
    columns = CYCLE_COLUMNS + [f"amplitude_w{k + 1}" for k in range(n_w)] + _TAIL_COLUMNS
    empty = pd.DataFrame({c: pd.Series(dtype=_dtype(c)) for c in columns})
    why = None
    if not len(hopf):
        why = f"no Hopf crossing in {v_min:g} .. {v_max:g} m/s"
    elif _is_linear(model):
        why = ("the equations are linear (linear creep, uniform geometry, no flange in reach): "
               "no isolated periodic orbit")
    if why is not None:
        return LimitCycles(empty, status=NO_BRANCH, stopped=(f"{NO_BRANCH}: {why}",),
                           linear_speed=linear_speed, states=np.zeros((0, len(model.states))),
                           **context)
    limit = _derailment_limit(model)
    rows, states, stopped = [], [], []
    n = len(model.states)
    shoot = None
    bar = _progress.progress_bar(desc="limit cycles", progress=progress, unit="point")
    try:
        for branch, crossing in enumerate(hopf.itertuples()):
            start = _hopf_start(model, crossing.speed, crossing.frequency)
            sigma, z0, _, _, period = start
            shoot = _Shooting(model, sigma) if shoot is None else shoot
            shoot.sigma, shoot.grid = sigma, None
            scale = _Scale(sigma, period)
            points, kinds, why = _branch(shoot, model, scale, start, v_min, v_max, max_points,
                                         limit, bar)
            stopped.append(why)
            if not points:
                continue
            first, _ = _row(branch, points[0], model, sigma)
            rows.append(_hopf_row(branch, crossing, period, first, n_w, model, z0))
            states.append(np.zeros(n))
            for point, kind in zip(points, kinds):
                rows.append(_row(branch, point, model, sigma, kind)[0])
                states.append(point.z[:n])
            _fold_stability(rows)
    finally:
        bar.close()
    table = pd.DataFrame(rows, columns=columns).astype({c: _dtype(c) for c in columns})
    status = "found" if rows else NO_BRANCH
    return LimitCycles(table, status=status, stopped=tuple(stopped), linear_speed=linear_speed,
                       evaluations=shoot.evaluations if shoot else 0,
                       states=np.array(states).reshape(-1, n), **context)


def _dtype(column):
    if column in ("branch",):
        return int
    if column == "stable":
        return bool
    if column == "kind":
        return object
    return float


def _hopf_row(branch, crossing, period, first, n_w, model, z0):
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
            neighbours = [rows[j]["stable"] for j in (k - 1, k + 1)
                          if 0 <= j < len(rows) and rows[j]["branch"] == row["branch"]
                          and rows[j]["kind"] != "hopf"]
            row["stable"] = any(neighbours)
