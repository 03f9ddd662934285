"""Track profiles and spectra: the lateral alignment the wheelsets run on (docs/model.md "Track
input").

A profile is the lateral alignment ``eta(x)`` [m] along the track, ``x`` [m] in the direction of
travel. Wheelset ``i`` sits at ``x_i(t) = x_start + v t + b_i`` and sees ``eta(x_i(t))``: every
wheelset the same profile, each delayed by its own position (:func:`wheelset_inputs`).

Kinds of profile, all :class:`TrackProfile` (callable on distances, each knowing its
``shortest_wavelength`` [m] for the choice of a time step):

- :func:`periodic_profile`, the seed's ``eta_0 cos(2 pi x / L)``, and :class:`SinusoidalProfile`,
  a sum of cosines;
- :func:`random_profile`, drawn from a spatial PSD, band-limited in wavelength and
  reproducible from a seed (a :class:`RandomProfile`);
- :func:`read_profile`, a measured profile from a CSV file (a :class:`SampledProfile`).

PSD convention, everywhere in railss: **one-sided, in the spatial angular wavenumber**
``Omega`` [rad/m], ``S(Omega)`` in [m^2/(rad/m)], so that the variance of the alignment is
``integral_0^inf S(Omega) dOmega`` [m^2]. The built-in spectra (:func:`track_psd`) are those of
docs/response.md "PSD convention".
"""

import dataclasses
import math

import numpy as np
from scipy import integrate, interpolate

from . import _files, _validate
from .config import defaults
from .model import linear_model

__all__ = ["TrackProfile", "SinusoidalProfile", "SampledProfile", "RandomProfile", "TrackPSD",
           "periodic_profile", "random_profile", "read_profile", "track_psd", "psd_names",
           "wheelset_inputs", "MIN_POINTS"]

#: Fewest points a sampled (measured) profile may have.
MIN_POINTS = 4


def __getattr__(name):
    # DEFAULT_BAND, the band of random profiles and PSD integrals, now lives in
    # railss.config.defaults["track.band"]; the old name reads it there.
    if name == "DEFAULT_BAND":
        return defaults["track.band"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def band_or_default(band):
    """``band`` [m], or ``defaults["track.band"]`` when None (shared with railss.response)."""
    return defaults["track.band"] if band is None else band


class TrackProfile:
    """A lateral alignment profile ``eta(x)`` [m] along the track (docs/model.md "Track input").

    Call it on distances ``x`` [m] (any shape) to get the alignment [m] there. Subclasses set
    ``shortest_wavelength`` [m] (the shortest wavelength the profile contains, for the choice of
    a time step) and ``extent`` (the distances [m] it covers, ``(-inf, inf)`` when unbounded),
    and implement ``_evaluate``.
    """

    shortest_wavelength = math.nan
    extent = (-math.inf, math.inf)

    def __call__(self, x):
        x = _validate.array(x, "track profile: distances x", "m")
        low, high = self.extent
        if x.size and (x.min() < low or x.max() > high):
            raise ValueError(
                f"{self!r} covers {low:g} m to {high:g} m of track, but distances from "
                f"{x.min():g} m to {x.max():g} m are needed; use a longer profile, a shorter "
                f"duration or another x_start")
        return self._evaluate(x)

    def _evaluate(self, x):  # pragma: no cover - abstract
        raise NotImplementedError


class SinusoidalProfile(TrackProfile):
    """A sum of cosines, ``eta(x) = sum_k a_k cos(2 pi x / L_k + phi_k)`` (docs/model.md "Track
    input").

    Parameters
    ----------
    amplitudes : array_like
        Amplitudes ``a_k`` [m].
    wavelengths : array_like
        Wavelengths ``L_k`` [m], each > 0.
    phases : array_like or float
        Phases ``phi_k`` [rad] at ``x = 0``.
    """

    def __init__(self, amplitudes, wavelengths, phases=0.0):
        amplitudes, wavelengths, phases = np.broadcast_arrays(*(
            np.atleast_1d(_validate.array(values, f"sinusoidal profile: {name}", unit))
            for name, unit, values in (("amplitudes", "m", amplitudes),
                                       ("wavelengths", "m", wavelengths),
                                       ("phases", "rad", phases))))
        if amplitudes.ndim != 1 or amplitudes.size == 0:
            raise ValueError("a sinusoidal profile needs a 1-D list of at least one component")
        if np.any(wavelengths <= 0):
            raise ValueError(f"sinusoidal profile: wavelengths must be > 0 m, got {wavelengths}")
        self.amplitudes, self.wavelengths, self.phases = (
            a.copy() for a in (amplitudes, wavelengths, phases))
        self.shortest_wavelength = float(wavelengths.min())

    def __repr__(self):
        if self.amplitudes.size == 1:
            return (f"SinusoidalProfile(eta_0={self.amplitudes[0]:g} m, "
                    f"L={self.wavelengths[0]:g} m)")
        return f"SinusoidalProfile({self.amplitudes.size} components)"

    def _evaluate(self, x):
        eta = np.zeros_like(x)
        for a, wavelength, phase in zip(self.amplitudes, self.wavelengths, self.phases):
            eta += a * np.cos(2 * np.pi * x / wavelength + phase)
        return eta


def periodic_profile(eta0, wavelength):
    """The seed's periodic irregularity ``eta(x) = eta_0 cos(2 pi x / L)`` (docs/model.md "Track
    input").

    Wheelset ``i`` then sees ``eta_0 cos(2 pi (v t + b_i) / L)``, the seed's input.

    Parameters
    ----------
    eta0 : float
        Amplitude ``eta_0`` [m].
    wavelength : float
        Wavelength ``L`` [m], > 0.

    Returns
    -------
    SinusoidalProfile
    """
    eta0 = _validate.number(eta0, "periodic profile: eta0", "m")
    wavelength = _validate.number(wavelength, "periodic profile: wavelength", "m", positive=True)
    return SinusoidalProfile([eta0], [wavelength])


class SampledProfile(TrackProfile):
    """A profile given at points along the track, interpolated by a cubic spline.

    Parameters
    ----------
    x : array_like
        Distances [m], strictly increasing, at least :data:`MIN_POINTS` of them.
    eta : array_like
        Alignment at those distances [m].
    periodic : bool
        If true the profile repeats with period ``x[-1] - x[0]`` (then ``eta[-1]`` must equal
        ``eta[0]``) and covers the whole track; otherwise it covers ``x[0]`` to ``x[-1]`` only.
    shortest_wavelength : float, optional
        Shortest wavelength it contains [m]; by default twice the median point spacing (the
        Nyquist wavelength of the samples).
    name : str
        Where the data came from, for messages.

    Raises
    ------
    ValueError
        Unsorted, duplicated, non-finite or too few points, with the first offending point.
    """

    def __init__(self, x, eta, periodic=False, shortest_wavelength=None, name="samples",
                 _rows=None):
        x = _validate.array(x, f"{name}: distances x", "m", finite=False)
        eta = _validate.array(eta, f"{name}: alignments eta", "m", finite=False)
        rows = _rows if _rows is not None else [f"point {k}" for k in range(x.size)]
        _validate.check_samples(x, eta, rows, name, MIN_POINTS)
        spacing = np.diff(x)
        self.x, self.eta, self.name, self.periodic = x, eta, name, bool(periodic)
        self.shortest_wavelength = float(
            2 * np.median(spacing) if shortest_wavelength is None else _validate.number(
                shortest_wavelength, f"{name}: shortest_wavelength", "m", positive=True))
        if periodic:
            self.extent = (-math.inf, math.inf)
            self._spline = interpolate.CubicSpline(x, eta, bc_type="periodic")
        else:
            self.extent = (float(x[0]), float(x[-1]))
            self._spline = interpolate.CubicSpline(x, eta)

    def __repr__(self):
        return (f"{type(self).__name__}({self.name!r}, {self.x.size} points, "
                f"{self.x[0]:g} to {self.x[-1]:g} m)")

    def _evaluate(self, x):
        if self.periodic:
            x = self.x[0] + np.mod(x - self.x[0], self.x[-1] - self.x[0])
        return self._spline(x)


def read_profile(path):
    """A measured profile from a CSV file of distance [m], alignment [m] (docs/model.md "Track
    input").

    The file has two comma-separated columns; blank lines and lines starting with ``#`` are
    skipped, and the first remaining line may be a header (``distance,alignment``).

    Parameters
    ----------
    path : str or path-like
        The CSV file.

    Returns
    -------
    SampledProfile
        Covering the file's first to last distance, cubic-spline interpolated.

    Raises
    ------
    ValueError
        A malformed line, or unsorted, duplicated, non-finite or too few points (naming the
        line of the file).
    """
    x, eta, rows = _files.read_pairs(path, "distance [m], alignment [m]")
    return SampledProfile(x, eta, name=str(path), _rows=rows)


@dataclasses.dataclass(frozen=True)
class TrackPSD:
    """A one-sided spatial PSD of lateral alignment (docs/response.md "PSD convention").

    ``S(Omega) = k A Omega_c^2 / ((Omega^2 + Omega_r^2) (Omega^2 + Omega_c^2))``, Omega [rad/m],
    S [m^2/(rad/m)], one-sided: the variance is ``integral_0^inf S dOmega`` [m^2]. The FRA
    classes have ``k = 0.25, Omega_r = 0``; the ERRI/German spectra ``k = 1``.

    Attributes
    ----------
    name : str
        E.g. ``"fra5"``.
    A : float
        Roughness coefficient [m^2 rad/m].
    omega_c : float
        Corner wavenumber Omega_c [rad/m].
    omega_r : float
        Low corner wavenumber Omega_r [rad/m] (0 for the FRA classes).
    k : float
        Scale factor [-].
    note : str
        Source and how sure it is.
    """

    name: str
    A: float
    omega_c: float
    omega_r: float = 0.0
    k: float = 1.0
    note: str = ""

    def __post_init__(self):
        for name, unit, positive in (("A", "m^2 rad/m", False), ("omega_c", "rad/m", True),
                                     ("omega_r", "rad/m", False), ("k", "-", False)):
            value = _validate.number(getattr(self, name), f"track PSD {self.name!r}: {name}",
                                     unit, positive=positive, minimum=None if positive else 0.0)
            object.__setattr__(self, name, value)

    def __call__(self, omega):
        """S(Omega) [m^2/(rad/m)] at spatial wavenumbers ``omega`` [rad/m] (one-sided)."""
        w2 = np.asarray(omega, dtype=float) ** 2
        with np.errstate(divide="ignore"):
            return (self.k * self.A * self.omega_c ** 2
                    / ((w2 + self.omega_r ** 2) * (w2 + self.omega_c ** 2)))

    def variance(self, band=None):
        """Variance of the alignment in a wavelength band [m^2], ``integral S dOmega``.

        Parameters
        ----------
        band : (float, float), optional
            Shortest and longest wavelength [m]; default ``defaults["track.band"]`` (1 to
            120 m).
        """
        low, high = _validate.wavenumber_band(band_or_default(band))
        return integrate.quad(self, low, high, limit=200)[0]


_FRA_NOTE = ("FRA class {n} alignment, docs/response.md 'PSD convention' ({sure}); "
             "A_a = {a} cm^2 rad/m")
_ERRI_NOTE = "ERRI/German {level} level, docs/response.md 'PSD convention' (quoted)"
_FRA_A = {1: (3.3634, "unverified"), 2: (1.2107, "unverified"), 3: (0.4128, "unverified"),
          4: (0.3027, "unverified"), 5: (0.0762, "quoted"), 6: (0.0339, "quoted")}
_PSDS = {f"fra{n}": TrackPSD(f"fra{n}", a * 1e-4, 0.8245, 0.0, 0.25,
                             _FRA_NOTE.format(n=n, sure=sure, a=a))
         for n, (a, sure) in _FRA_A.items()}
_PSDS.update({f"erri-{level}": TrackPSD(f"erri-{level}", a, 0.8246, 0.0206, 1.0,
                                        _ERRI_NOTE.format(level=level))
              for level, a in (("low", 2.119e-7), ("high", 6.125e-7))})


def psd_names():
    """Names of the built-in track spectra (for :func:`track_psd`)."""
    return tuple(_PSDS)


def track_psd(name):
    """A built-in lateral-alignment PSD by name (docs/response.md "PSD convention").

    Parameters
    ----------
    name : str or TrackPSD or callable
        ``"fra1"`` .. ``"fra6"`` (FRA classes; 6 is the best track; classes 1-4 are unverified
        values), ``"erri-low"`` or ``"erri-high"``. A TrackPSD or any callable ``S(Omega)``
        (one-sided, Omega [rad/m], S [m^2/(rad/m)]) is returned as is.

    Returns
    -------
    TrackPSD or callable

    Raises
    ------
    ValueError
        Unknown name, with the closest names.
    """
    if callable(name):
        return name
    key = str(name).strip().lower()
    if key not in _PSDS:
        hint = _validate.suggest(key, tuple(_PSDS))
        raise ValueError(f"unknown track PSD {name!r}{hint} (known: "
                         f"{', '.join(_PSDS)}; or pass a callable S(Omega) [m^2/(rad/m)])")
    return _PSDS[key]



class RandomProfile(SampledProfile):
    """A random profile drawn by :func:`random_profile`; a periodic :class:`SampledProfile`.

    Attributes
    ----------
    psd : callable
        The one-sided spatial PSD it was drawn from, S(Omega) [m^2/(rad/m)], Omega [rad/m].
    band : (float, float)
        Its wavelength band [m].
    seed : int or None
        The random seed.
    wavenumbers, amplitudes, phases : ndarray
        Its cosine components: ``eta(x) = sum a_n cos(Omega_n x + phi_n)`` at the grid points,
        Omega_n [rad/m], a_n [m], phi_n [rad].
    """


def random_profile(psd, length=None, band=None, seed=None, dx=None):
    """A random alignment profile with a given one-sided spatial PSD (docs/response.md "PSD
    convention").

    The profile is a sum of cosines at the wavenumbers ``Omega_n = 2 pi n / length`` [rad/m]
    inside the band, amplitudes ``a_n = sqrt(2 S(Omega_n) dOmega_n)`` [m] and independent
    uniform random phases, so that its mean square over one period is
    ``sum_n S(Omega_n) dOmega_n``, a quadrature of ``integral S dOmega`` over the band (S
    one-sided, [m^2/(rad/m)]; ``dOmega_n`` is ``2 pi / length`` clipped to the band, which
    makes it the trapezoid rule when the band's ends are lines). It is sampled on a grid of
    step ``dx`` by an inverse FFT and repeats with period ``length``; between the grid points a
    periodic cubic spline interpolates it (error below 1e-5 of the RMS with the default
    ``dx``). Left out, ``length``, ``band`` and ``dx`` come from :data:`railss.config.defaults`
    (keys ``track.*``). Only the phases are random, so one period has the target spectrum exactly.

    Parameters
    ----------
    psd : str or callable
        A name for :func:`track_psd` or a callable S(Omega) [m^2/(rad/m)], Omega [rad/m].
    length : float, optional
        Period of the profile [m], at least the longest wavelength of the band; default
        ``defaults["track.length"]`` (5000 m).
    band : (float, float), optional
        Shortest and longest wavelength [m]; default ``defaults["track.band"]`` (1 to 120 m).
    seed : int or numpy.random.Generator, optional
        For reproducible phases.
    dx : float, optional
        Grid step [m]; default the shortest wavelength divided by
        ``defaults["track.points_per_wavelength"]`` (32).

    Returns
    -------
    RandomProfile
    """
    psd = track_psd(psd)
    band = band_or_default(band)
    low, high = _validate.wavenumber_band(band)
    shortest = 2 * np.pi / high
    if dx is None:
        dx = shortest / _validate.count(defaults["track.points_per_wavelength"],
                                        'defaults["track.points_per_wavelength"]', minimum=5)
    dx = _validate.number(dx, "random profile: dx", "m")
    length = _validate.number(defaults["track.length"] if length is None else length,
                              "random profile: length", "m")
    seed = _validate.seed(seed, "random profile: seed")
    if not (math.isfinite(length) and length >= 2 * np.pi / low):
        raise ValueError(f"random profile: length must be at least the longest wavelength "
                         f"{2 * np.pi / low:g} m, got {length!r}")
    if not (math.isfinite(dx) and 0 < dx < shortest / 4):
        raise ValueError(f"random profile: dx must be > 0 and below a quarter of the shortest "
                         f"wavelength ({shortest / 4:g} m), got {dx!r}")
    # the grid, its spectrum and the spline's coefficients: about 8 doubles per point
    _validate.check_size("the random profile", length / dx, 8 * 8,
                         hint="a shorter length (it repeats with that period)",
                         items="grid points")
    n_grid = 2 * math.ceil(length / dx / 2)
    d_omega = 2 * np.pi / length
    n = np.arange(n_grid // 2 + 1)
    wavenumbers = n * d_omega
    inside = (wavenumbers >= low * (1 - 1e-12)) & (wavenumbers <= high * (1 + 1e-12))
    if not inside.any():
        raise ValueError(f"random profile: no wavenumber of spacing {d_omega:g} rad/m falls in "
                         f"the band {band!r}; use a longer profile")
    values = _validate.psd_values(psd, wavenumbers[inside], "random profile")
    # Each line stands for the wavenumbers within d_omega / 2 of it, clipped to the band (the
    # trapezoid rule when the band's ends are lines).
    centre = wavenumbers[inside]
    width = (np.minimum(centre + d_omega / 2, high) - np.maximum(centre - d_omega / 2, low))
    amplitudes = np.zeros(n.size)
    amplitudes[inside] = np.sqrt(2 * values * np.maximum(width, 0.0))
    phases = np.random.default_rng(seed).uniform(0, 2 * np.pi, n.size)
    # irfft(X)[k] = (1/N) sum_n X_n e^{j 2 pi n k / N} (Hermitian): X_n = N a_n e^{j phi_n} / 2.
    spectrum = 0.5 * n_grid * amplitudes * np.exp(1j * phases)
    eta = np.fft.irfft(spectrum, n_grid)
    x = np.arange(n_grid + 1) * (length / n_grid)
    profile = RandomProfile(x, np.append(eta, eta[0]), periodic=True, shortest_wavelength=shortest,
                            name=f"random {getattr(psd, 'name', 'psd')} seed={seed}")
    profile.psd, profile.band, profile.seed = psd, (shortest, 2 * np.pi / low), seed
    profile.wavenumbers, profile.amplitudes, profile.phases = (
        wavenumbers[inside], amplitudes[inside], phases[inside])
    return profile


def wheelset_inputs(vehicle, profile, v, t, x_start=0.0):
    """The track irregularity under every wheelset, each delayed by its position (docs/model.md
    "Track input").

    Wheelset ``i`` is at ``x_i(t) = x_start + v t + b_i`` and sees ``eta(x_i(t))``; the
    positions ``b_i`` are ``linear_model(vehicle).positions`` (so every layout works).

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    profile : TrackProfile or callable
        Alignment ``eta(x)`` [m] at distances x [m].
    v : float
        Forward speed [m/s], > 0.
    t : array_like
        Times [s], 1-D.
    x_start : float
        Position of the carbody centre on the track at ``t = 0`` [m].

    Returns
    -------
    ndarray
        Shape ``(n_wheelsets, len(t))`` [m], rows in the order of the inputs ``eta1 ..``.
    """
    v = _validate.speed(v)
    x_start = _validate.number(x_start, "x_start", "m")
    if not callable(profile):
        raise ValueError(f"profile must be a track profile (a callable eta(x) [m] of "
                         f"distance), got {_validate.show(profile)}")
    t = _validate.array(t, "t", "s")
    if t.ndim != 1:
        raise ValueError(f"t must be a 1-D array of times [s], got shape {t.shape}")
    positions = linear_model(vehicle).positions
    x = x_start + v * t[None, :] + positions[:, None]
    try:
        eta = np.asarray(profile(x), dtype=float)
    except (TypeError, ValueError) as error:
        if isinstance(profile, TrackProfile):
            raise  # its own message says what is wrong
        raise ValueError(f"the track profile {_validate.show(profile)} failed on an array of "
                         f"distances [m]: {error}") from None
    if eta.shape != x.shape:
        raise ValueError(f"the track profile must give one alignment [m] per distance, shape "
                         f"{x.shape}, got shape {eta.shape}")
    bad = ~np.isfinite(eta)
    if bad.any():
        i, k = np.argwhere(bad)[0]
        raise ValueError(f"the track profile is not finite at {x[i, k]:g} m (got "
                         f"{_validate.show(eta[i, k])}, under wheelset {i + 1} at t = "
                         f"{t[k]:g} s)")
    return eta
