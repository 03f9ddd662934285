"""Pole loci: the poles of a vehicle over speed, ordered into continuous branches by the
overlap of their eigenvectors (docs/stability.md, "Poles over speed"), :func:`pole_locus` and
its result :class:`PoleLocus`.

:func:`track`, the branch matching, is shared for tests; it is not exported from ``railss``.
"""

import dataclasses

import numpy as np
import pandas as pd
from scipy import optimize

from .. import _dense, _validate
from ..config import defaults
from ..model import linear_model
from ..vehicle_file import load_vehicle
from .critical import CriticalSpeed, critical_speed
from .labels import eigenpair_labels
from .spectrum import damping_ratio, max_growth, model_floor

__all__ = ["PoleLocus", "pole_locus", "track"]

def track(values, vectors):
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
        The label of each branch, for legends and colours: its pole's label (:attr:`mode_labels`)
        at the first speed where it is unstable, else where it is least damped
        (docs/stability.md, "Labels on a locus").
    critical : CriticalSpeed
        :func:`critical_speed` over the locus's speed range.
    mode_labels : ndarray of str
        ``mode_labels[k, b]``, the label of pole ``poles[k, b]`` by the rule of :func:`modes`
        at ``speeds[k]`` (its own eigenvector), shape of :attr:`poles`; None gives every pole
        its branch's label.
    """

    vehicle: str
    speeds: np.ndarray
    poles: np.ndarray
    labels: tuple
    critical: CriticalSpeed
    mode_labels: np.ndarray = None

    def __post_init__(self):
        if self.mode_labels is None:
            labels = np.empty(self.poles.shape, dtype=object)
            labels[:] = np.array(self.labels, dtype=object)
            object.__setattr__(self, "mode_labels", labels)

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

    def to_pandas(self):
        """The locus as a long DataFrame that stands alone: one row per (speed, branch) with
        ``speed`` [m/s], ``branch``, ``label`` (the pole's, :attr:`mode_labels`),
        ``branch_label`` (:attr:`labels`), ``pole`` [rad/s], ``frequency_hz`` [Hz] and
        ``damping_ratio`` [-], then ``vehicle`` as a constant column (the critical speed is
        :attr:`critical`'s ``to_pandas()``)."""
        n_speeds, n_branches = self.poles.shape
        return pd.DataFrame({
            "speed": np.repeat(self.speeds, n_branches),
            "branch": np.tile(np.arange(n_branches), n_speeds),
            "label": np.asarray(self.mode_labels, dtype=object).ravel(),
            "branch_label": np.tile(np.array(self.labels, dtype=object), n_speeds),
            "pole": self.poles.ravel(),
            "frequency_hz": self.frequency_hz.ravel(),
            "damping_ratio": self.damping_ratio.ravel(), "vehicle": self.vehicle})

    def to_frame(self):
        """The same as :meth:`to_pandas` (the older name)."""
        return self.to_pandas()

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.pole_locus_plot`; returns its Figure."""
        from ..stability_plot import pole_locus_plot

        return pole_locus_plot(self, **kwargs)


def pole_locus(vehicle, speeds, tol=None):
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
    tol : float, optional
        Tolerance of the critical speed stored in the locus [m/s] (default
        ``railss.defaults["critical_speed.tol"]``, 1e-3).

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
    tol = _validate.number(defaults["critical_speed.tol"] if tol is None else tol, "tol", "m/s",
                           positive=True)
    speeds = _validate.array(speeds, "speeds", "m/s")
    if speeds.ndim != 1 or len(speeds) < 2 or np.any(np.diff(speeds) <= 0):
        raise ValueError("speeds must be at least two strictly increasing speeds [m/s], got "
                         f"{np.array2string(speeds, threshold=6)}")
    model = linear_model(vehicle)
    # per speed: A(v), its eigenvectors (complex: twice A) and their copy ordered into branches
    _validate.check_size("the pole locus", speeds.size, 5 * model.state_matrices[0].nbytes,
                         hint="fewer speeds", items="speeds")
    with _dense.single_threaded_blas():
        values, vectors = np.linalg.eig(model.state_matrix(speeds))
    branches, vectors = track(values, vectors)

    # Every pole labelled at its own speed by the one rule of modes(); a branch's label for
    # legends is its pole's at the first unstable speed, else at the least damped one.
    mode_labels = eigenpair_labels(model, branches, vectors)
    unstable = max_growth(branches[..., None], model_floor(model, speeds)[:, None]) > 0
    at = np.where(unstable.any(axis=0), unstable.argmax(axis=0),
                  damping_ratio(branches).argmin(axis=0))
    labels = tuple(mode_labels[k, b] for b, k in enumerate(at))
    critical = critical_speed(vehicle, v_min=float(speeds[0]), v_max=float(speeds[-1]), tol=tol)
    return PoleLocus(vehicle.name, speeds, branches, labels, critical, mode_labels)
