"""Mode labels: which bodies and motions a pole's eigenvector moves (docs/stability.md, "The
labelling rule"), and :func:`modes`, the table of a vehicle's modes at one speed, and its
result :class:`ModeTable`.

:func:`mode_label` (the rule on an eigenvector's energy shares), :func:`internal_label` (a yaw
damper stroke's own mode) and :func:`eigenpair_label` (both, for one eigenpair) are shared by
the modules of this package; they are not exported from ``railss``.
"""

import dataclasses
import functools

import numpy as np
import pandas as pd

from .. import _validate
from ..model import linear_model
from ..vehicle_file import load_vehicle
from .spectrum import damping_ratio, eigenpairs
from .._results import ResultTable

__all__ = ["ModeTable", "modes", "mode_label", "internal_label", "eigenpair_label",
           "eigenpair_labels"]

#: Thresholds of the mode-labelling rule (docs/stability.md, "The labelling rule").
SWAY_SHARE = 0.2          # carbody lateral and roll each >= this share of the carbody energy
PHASE_SHARE = 0.25        # each bogie >= this share of the bogies' energy: in/out of phase
HUNTING_WHEELSETS = 0.1   # a hunting mode's wheelsets carry >= this share of its energy
HUNTING_MOTION = 0.01     # ... lateral and yaw each >= this share of the wheelsets' energy
HUNTING_DAMPING = 0.5     # hunting is oscillatory: damping ratio below this
STRETCH_FLOOR = 1e-6      # a yaw damper's own mode stretches its springs more than rounding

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


def mode_label(coordinates, shares, q, pole):
    """The mode label of one eigenvector: the rule of docs/stability.md, "The labelling rule".

    ``shares``: energy share per coordinate; ``q``: the eigenvector's displacement part. The
    label names the body group and the motion of the dominant coordinate (the one of largest
    share, the ``dominant`` column of :func:`modes`), so the two always agree.
    """
    table = _coordinate_index(coordinates)
    values = np.asarray(shares).tolist()
    parts = {key: sum(values[j] for j in i) for key, i in table.items()}

    def total(group=None, body=None, motion=None):
        return sum(part for (g, b, m), part in parts.items()
                   if group in (None, g) and body in (None, b) and motion in (None, m))

    top = int(np.argmax(shares))
    (group, body, motion), = [key for key, i in table.items() if top in i]
    energy = total(group=group)
    suffix = "" if pole.imag != 0 else " (aperiodic)"
    # Hunting is the kinematic oscillation of the wheelsets rolling on their conicity: an
    # oscillatory pole whose wheelsets carry energy in both lateral and yaw motion, dominated
    # by a lateral coordinate (or a wheelset's yaw; a bogie's yaw is its own mode).
    wheelsets = total(group="wheelsets")
    hunting = (pole.imag != 0 and damping_ratio(pole) < HUNTING_DAMPING
               and (motion == "lateral" or (group, motion) == ("wheelsets", "yaw"))
               and wheelsets >= HUNTING_WHEELSETS
               and min(total(group="wheelsets", motion="lateral"),
                       total(group="wheelsets", motion="yaw")) >= HUNTING_MOTION * wheelsets)

    if group == "carbody":
        roll = total(group=group, motion="roll")
        if (motion != "yaw" and total(group=group, motion="lateral") >= SWAY_SHARE * energy
                and roll >= SWAY_SHARE * energy):
            # Lateral motion at height z above the centre of mass is y - z phi: the roll centre
            # is at z = y / phi, below the centre of mass (lower sway) when y and phi oppose.
            (y,), (phi,) = table[group, "c", "lateral"], table[group, "c", "roll"]
            side = "lower" if (q[y] * np.conj(q[phi])).real < 0 else "upper"
            return f"carbody {side} sway{suffix}"
        return f"carbody {motion}{suffix}"
    kind = "hunting" if hunting else motion
    if group == "wheelsets":
        return f"wheelset {kind}{suffix}"
    bogies = sorted({b for (g, b, _) in table if g == "bogies"})
    if len(bogies) < 2:
        return f"bogie {kind}{suffix}"
    if min(total(body=b) for b in bogies) >= PHASE_SHARE * energy:
        (i1,), (i2,) = table["bogies", "b1", motion], table["bogies", "b2", motion]
        phase = "in phase" if (q[i1] * np.conj(q[i2])).real > 0 else "out of phase"
        return f"bogie {kind}, {phase}{suffix}"
    where = "leading" if body == bogies[0] else "trailing"
    return f"{where} bogie {kind}{suffix}"


def internal_label(model, pole, vector):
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


def eigenpair_label(model, values, vectors, k):
    """The label of eigenpair ``k`` of ``(values, vectors)`` from ``np.linalg.eig``."""
    internal = internal_label(model, values[k], vectors[:, k])
    if internal:
        return internal
    share = _energy_shares(model, vectors[:, [k]])[:, 0]
    return mode_label(model.coordinates, share, vectors[:len(model.coordinates), k], values[k])


def eigenpair_labels(model, values, vectors):
    """The label of every eigenpair of a stack: ``values`` ``(..., n)``, ``vectors`` ``(...,
    n, n)`` from ``np.linalg.eig``; an object array of the shape of ``values``, each entry
    :func:`eigenpair_label`'s."""
    n = len(model.coordinates)
    shares = _energy_shares(model, vectors)
    labels = np.empty(values.shape, dtype=object)
    for index in np.ndindex(values.shape[:-1]):
        labels[index] = [internal_label(model, values[index][k], vectors[index][:, k])
                         or mode_label(model.coordinates, shares[index][:, k],
                                       vectors[index][:n, k], values[index][k])
                         for k in range(values.shape[-1])]
    return labels


def _mode_rows(model, values, vectors):
    """Label and energy-share summary of each eigenpair (one speed)."""
    shares = _energy_shares(model, vectors)
    labels = eigenpair_labels(model, values, vectors)  # from the same shares, once
    table = _coordinate_index(model.coordinates)
    rows = []
    for k, pole in enumerate(values):
        share = shares[:, k]
        groups = {g: sum(share[i].sum() for (gg, _, _), i in table.items() if gg == g)
                  for g in _BODY_GROUPS.values()}
        top = int(np.argmax(share))
        rows.append({"pole": pole, "label": labels[k],
                     **{f"share_{g}": float(s) for g, s in groups.items()},
                     "dominant": model.coordinates[top], "dominant_share": float(share[top])})
    return rows


@dataclasses.dataclass(frozen=True, eq=False)
class ModeTable(ResultTable):
    """The modes of a vehicle at one speed (:func:`modes`).

    Column access ``table["label"]`` (a copy, ``pandas.Series``) and ``len(table)`` work on
    the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns: ``pole`` (complex) [rad/s]; ``frequency_hz``, the natural frequency ``|s|/2pi``
    [Hz]; ``damped_frequency_hz``, ``Im(s)/2pi`` [Hz]; ``damping_ratio`` ``-Re(s)/|s|`` [-];
    ``label``; ``share_carbody``, ``share_bogies``, ``share_wheelsets``, the kinetic energy
    shares of the bodies [-]; ``dominant``, the coordinate with the largest share, and
    ``dominant_share`` [-].

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    speed : float
        The forward speed [m/s].
    """

    vehicle: str
    speed: float
    CONTEXT = ("vehicle", "speed")

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.pole_map_plot`; returns its Figure."""
        from ..stability_plot import pole_map_plot

        return pole_map_plot(self, **kwargs)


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
    ModeTable
        One row per mode, sorted by natural frequency (the columns in :class:`ModeTable`);
        ``vehicle`` and ``speed`` [m/s] are its attributes, and constant columns of
        ``to_pandas()``.

    Examples
    --------
    >>> import railss
    >>> table = railss.modes("seed", 61.0)
    >>> table["label"][table["damping_ratio"].idxmin()]
    'bogie hunting, in phase'
    """
    vehicle = load_vehicle(vehicle)
    model = linear_model(vehicle)
    speed = _validate.speed(v)
    values, vectors = eigenpairs(model, speed)
    keep = np.flatnonzero(values.imag >= 0)
    table = pd.DataFrame(_mode_rows(model, values[keep], vectors[:, keep]))
    s = table["pole"].to_numpy()
    table.insert(1, "frequency_hz", np.abs(s) / (2 * np.pi))
    table.insert(2, "damped_frequency_hz", s.imag / (2 * np.pi))
    table.insert(3, "damping_ratio", damping_ratio(s))
    table = table.sort_values(["frequency_hz", "damping_ratio"], ignore_index=True)
    return ModeTable(table, vehicle=vehicle.name, speed=speed)
