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

__all__ = ["ModeTable", "modes", "mode_label", "internal_label", "eigenpair_label"]

#: Thresholds of the mode-labelling rule (docs/stability.md, "The labelling rule").
SWAY_SHARE = 0.2          # carbody lateral and roll each >= this share of the carbody energy
PHASE_SHARE = 0.25        # each bogie >= this share of the bogies' energy: in/out of phase
HUNTING_WHEELSETS = 0.1   # a bogie lateral mode with wheelsets >= this share hunts
HUNTING_MOTION = 0.05     # a wheelset mode with lateral and yaw each >= this share hunts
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
        label = (internal_label(model, pole, vectors[:, k])
                 or mode_label(model.coordinates, share, vectors[:len(model.coordinates), k], pole))
        rows.append({"pole": pole, "label": label,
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
