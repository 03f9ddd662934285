"""The validators every module shares: numbers, speeds, sizes and the model's conditioning.

One place decides what a valid number, speed or size is, so that the API and the command line
refuse the same inputs with the same message (README, "Reliability"). Each check returns the
value in the form the caller computes with, or raises ``ValueError`` naming the argument, its
unit, the value and the limit.
"""

import difflib
import math
import numbers
import os

import numpy as np

__all__ = ["SPEED_RANGE", "MEMORY_LIMIT", "ROUNDING_LIMIT", "show", "number", "count", "array",
           "seed", "speeds", "speed", "check_size", "memory_limit", "memory_size",
           "size_text", "SettingError", "check_conditioning"]

#: Speeds the model accepts [m/s]. Below 0.01 m/s the creep damping ``C_r / v`` outgrows
#: every other term of ``A(v)`` by more than a million and the poles that matter drown in its
#: rounding; above 1000 m/s (six times the railway speed record of 160 m/s) linear creep with
#: constant coefficients describes no wheel-rail contact, and the searches lose their scale.
SPEED_RANGE = (0.01, 1000.0)
#: Default limit of the memory one computation may claim [bytes]; raise it with the
#: environment variable ``RAILSS_MAX_MEMORY`` (e.g. ``8e9`` or ``8G``: :func:`memory_size`) or
#: ``railss --max-memory``; :func:`check_size` reads it when it sizes a computation.
MEMORY_LIMIT = 2e9
#: Largest rounding error of the poles [1/s], about ``eps ||A(v)||``, at which the stability
#: decision still means something: a growth rate of 0.01 1/s doubles an amplitude in 70 s.
ROUNDING_LIMIT = 1e-2

_EPS = np.finfo(float).eps


def suggest(key, valid):
    """``"; did you mean 'x'?"`` for the names of ``valid`` closest to ``key``, else ``""``."""
    close = difflib.get_close_matches(key, valid, n=3, cutoff=0.6)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def show(value):
    """A value as a message shows it: numbers plainly (``0.0``, not ``np.float64(0.0)``)."""
    if isinstance(value, (bool, np.bool_)):
        return repr(bool(value))
    if isinstance(value, numbers.Integral):
        text = str(int(value))
        return text if len(text) <= 20 else f"an integer of {len(text)} digits"
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, np.ndarray) and value.size > 6:
        return f"an array of shape {value.shape}"
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def number(value, name, unit="", *, finite=True, positive=False, minimum=None):
    """``value`` as a float: any real number (numpy scalars too), never a bool or a string.

    Parameters
    ----------
    value : object
        The value to check.
    name : str
        Its name in the message, e.g. ``"duration"``.
    unit : str
        Its unit for the message, e.g. ``"s"``.
    finite : bool
        Refuse inf and nan (default).
    positive : bool
        Refuse values <= 0.
    minimum : float, optional
        Refuse values below it.
    """
    desc = ("a positive" if positive else "a") + (", finite number" if finite and positive
                                                  else " finite number" if finite else " number")
    message = f"{name} must be {desc}{f' [{unit}]' if unit else ''}, got "
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(message + show(value))
    try:
        result = float(value)
    except OverflowError:
        raise ValueError(message + show(value) + ", too large for a float") from None
    if (finite and not math.isfinite(result)) or (positive and not result > 0):
        raise ValueError(message + show(result))
    if minimum is not None and result < minimum:
        raise ValueError(f"{name} must be >= {minimum:g}{f' [{unit}]' if unit else ''}, got "
                         f"{show(result)}")
    return result


def count(value, name, minimum=1):
    """``value`` as an int >= ``minimum``: an integer, or a float with an integer value."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {show(value)}")
    if isinstance(value, numbers.Integral):
        result = int(value)
    else:
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ValueError(f"{name} must be an integer >= {minimum}, got {show(value)}")
        result = int(value)
    if result < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {show(value)}")
    return result


def _has_bool(value):
    """Whether a list or tuple holds a bool anywhere (numpy turns ``[True, 1.0]`` into floats)."""
    if isinstance(value, (bool, np.bool_)):
        return True
    return isinstance(value, (list, tuple)) and any(_has_bool(item) for item in value)


def array(value, name, unit="", *, finite=True):
    """``value`` as a float ndarray of real numbers: never bools, strings or complex numbers.

    Parameters
    ----------
    value : array_like
        A number or a (nested) sequence or array of numbers.
    name : str
        Its name in the message, e.g. ``"omega"``.
    unit : str
        Its unit for the message, e.g. ``"rad/s"``.
    finite : bool
        Refuse inf and nan (default), naming the first such value.
    """
    unit_text = f" [{unit}]" if unit else ""
    message = f"{name} must be {'finite ' if finite else ''}real numbers{unit_text}, got "
    if isinstance(value, (str, bytes)) or _has_bool(value):
        raise ValueError(message + show(value))
    try:
        result = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(message + show(value)) from None
    if result.dtype == object:  # huge Python ints, None, mixtures: each must be a number
        items = [number(item, name, unit, finite=finite) for item in result.ravel()]
        result = np.array(items, dtype=float).reshape(result.shape)
    elif result.dtype.kind not in "iuf":
        raise ValueError(message + show(value))
    result = result.astype(float)
    if finite:
        bad = np.flatnonzero(~np.isfinite(result))
        if bad.size:
            raise ValueError(f"{name} must be finite{unit_text}, got "
                             f"{show(float(result.ravel()[bad[0]]))}")
    return result


def seed(value, name="seed"):
    """A random seed as numpy takes it (None, an integer >= 0, a Generator ...), never a bool."""
    if isinstance(value, (bool, np.bool_, str, bytes)) or (
            isinstance(value, numbers.Real) and not isinstance(value, numbers.Integral)):
        raise ValueError(f"{name} must be an integer >= 0, a numpy.random.Generator or None, "
                         f"got {show(value)}")
    if isinstance(value, numbers.Integral) and value < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {show(value)}")
    return value


def _range_text():
    low, high = SPEED_RANGE
    return (f"{low:g} to {high:g} m/s (below {low:g} m/s the creep damping, divided by v, "
            f"swamps the model's rounding; above {high:g} m/s no wheel-rail contact is linear "
            "creep)")


def speeds(v, name="speed"):
    """Speed(s) [m/s] as a float array, each inside :data:`SPEED_RANGE`; else ValueError.

    Accepts a number or an array of numbers (numpy scalars too), never strings or bools.
    """
    if isinstance(v, (str, bytes)):
        raise ValueError(f"{name} must be a number [m/s], got {show(v)}")
    try:
        array = np.asarray(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number [m/s], got {show(v)}") from None
    if array.dtype == object:  # huge Python ints, None, mixtures: each must be a number
        items = [number(item, name, "m/s", finite=False) for item in array.ravel()]
        array = np.array(items, dtype=float).reshape(array.shape)
    elif array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be a number [m/s], got {show(v)}")
    array = array.astype(float)
    if array.size == 0:
        raise ValueError(f"no {name} given: need at least one speed [m/s]")
    low, high = SPEED_RANGE
    good = np.isfinite(array) & (array >= low) & (array <= high)
    if not np.all(good):
        bad = float(array[~good].ravel()[0])
        if not math.isfinite(bad) or bad <= 0:
            raise ValueError(f"{name} must be finite and > 0 m/s (creepage is divided by v), "
                             f"got {show(bad)}")
        raise ValueError(f"{name} must be {_range_text()}, got {bad:g} m/s")
    return array


def speed_range(v_min, v_max):
    """A search range ``(v_min, v_max)`` [m/s] of two speeds (see :func:`speeds`), ascending."""
    v_min, v_max = speed(v_min, "v_min"), speed(v_max, "v_max")
    if not v_min < v_max:
        raise ValueError(f"need v_min < v_max [m/s], got v_min={v_min:g}, v_max={v_max:g}")
    return v_min, v_max


def speed(v, name="speed"):
    """One speed [m/s] as a float (see :func:`speeds`); an array of several is refused."""
    array = speeds(v, name)
    if array.size != 1:
        raise ValueError(f"{name}: need one speed [m/s], got {array.size}")
    return float(array.ravel()[0])


#: The forms of a memory size (``RAILSS_MAX_MEMORY``, ``railss --max-memory``), for messages.
SIZE_FORMS = ("bytes as a number (2000000000, 2e9) or a number with K, M, G or T, powers of "
              "1000 (500M, 8G, 1.5T; a trailing B is allowed: 8GB), above 0")
_SIZE_FACTORS = {"": 1.0, "K": 1e3, "M": 1e6, "G": 1e9, "T": 1e12}


class SettingError(ValueError):
    """A setting of the environment (``RAILSS_MAX_MEMORY``) is wrong, not an argument."""


def memory_size(text, name="RAILSS_MAX_MEMORY"):
    """A memory size [bytes] from its text: ``8e9``, ``8G``, ``500M``, ``1.5T``, ``8GB``.

    The suffixes K, M, G and T are decimal (1e3 ... 1e12 bytes), as the messages print sizes;
    any positive finite size is accepted (``1K``, a limit of 1000 bytes, refuses nearly every
    computation, which is what it asks for).

    Parameters
    ----------
    text : str
        The size as written.
    name : str or None
        Where it was written, for the message (None: the message names only the text, for
        an option whose name argparse adds).

    Returns
    -------
    float
        The size [bytes].

    Raises
    ------
    ValueError
        One line naming ``name``, the text and the accepted forms (a :class:`SettingError`
        for the environment variable).
    """
    body = str(text).strip().upper()
    body = body[:-1] if body.endswith("B") else body
    suffix = body[-1:] if body[-1:] in _SIZE_FACTORS else ""
    try:
        size = float(body[:len(body) - len(suffix)]) * _SIZE_FACTORS[suffix]
    except ValueError:
        size = math.nan
    if not (math.isfinite(size) and size > 0):
        setting = name == "RAILSS_MAX_MEMORY"
        raise (SettingError if setting else ValueError)(
            f"{f'{name}=' if name else ''}{str(text)!r} is not a memory size: give "
            f"{SIZE_FORMS}" + ("; railss --max-memory SIZE overrides it" if setting else ""))
    return size


def memory_limit():
    """The memory limit [bytes]: ``RAILSS_MAX_MEMORY`` if set (:func:`memory_size`: ``8e9``,
    ``8G``, ``500M``), else :data:`MEMORY_LIMIT`.

    Read when a guard asks (:func:`check_size`), never at import: a bad value fails only the
    computation that needs the limit, with a message naming the variable. ``railss
    --max-memory`` sets the variable for its command (so worker processes see it too).
    """
    text = os.environ.get("RAILSS_MAX_MEMORY", "")
    return memory_size(text) if text.strip() else MEMORY_LIMIT  # the message shows it as set


#: The one range syntax of the command line and the study files: ``START:STOP:N``, N values
#: from START to STOP, both included (:func:`numpy.linspace`).
RANGE_SYNTAX = "START:STOP:N"


def value_range(text, what="the values", unit=""):
    """``"start:stop:n"`` (n values, ends included, as :func:`numpy.linspace`) or
    ``"a,b,c"`` as a float array; a ValueError that says what is wrong otherwise, e.g. a step
    given where the count is expected (``0.1:0.3:0.05``: did you mean ``0.1:0.3:5``?)."""
    text = str(text).strip()
    units = f" [{unit}]" if unit else ""
    if ":" not in text:
        try:
            return np.array([float(item) for item in text.split(",")])
        except ValueError:
            raise ValueError(f"{what}: {text!r} is not {RANGE_SYNTAX} or a comma-separated list "
                             f"of numbers{units}") from None
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        start, stop, count = (float(part) for part in parts)
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not {RANGE_SYNTAX} (N values from START to "
                         f"STOP, both included) or a comma-separated list of numbers{units}"
                         ) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ValueError(f"{what}: {text!r}: START and STOP must be finite")
    if count != int(count) if math.isfinite(count) else True:
        hint = ""
        if math.isfinite(count) and count > 0 and stop != start:
            steps = abs(stop - start) / count
            if abs(steps - round(steps)) < 1e-6 * max(1.0, steps):
                hint = f"; did you mean {parts[0]}:{parts[1]}:{round(steps) + 1}?"
        raise ValueError(f"{what}: {text!r}: N must be a whole number of values ({RANGE_SYNTAX}"
                         f", N values from START to STOP){hint}")
    if count < 1:
        raise ValueError(f"{what}: {text!r}: N must be at least 1")
    # the size first: 0.02:0.4:1000000000 would take 8 GB before anything else
    check_size(what, count, 8 * 25, hint="fewer values", items="values")
    return np.linspace(start, stop, int(count))


def size_text(n):
    """A size [bytes] as the messages print it: ``"4.5 GB"``, ``"100 kB"``, ``"12 bytes"``."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def check_size(what, n_items, bytes_per_item, hint="", items="items"):
    """Refuse, before allocating, a computation that would need more than the memory limit.

    The one estimate-and-refuse guard of railss: every function that allocates in proportion
    to an argument calls it (directly or through a guard of its module, e.g.
    :func:`railss.response.check_simulation_size`) before it allocates; the limit is
    :func:`memory_limit`, read now.

    Parameters
    ----------
    what : str
        What would be allocated, e.g. ``"the simulation"``.
    n_items : int or float
        How many items (samples, speeds, ...), said in the message; may be huge (an integer
        beyond a float) or inf.
    bytes_per_item : float
        Memory per item [bytes].
    hint : str
        What the user can change, e.g. ``"a shorter duration or a longer dt"``.
    items : str
        What the items are, e.g. ``"samples"``.
    """
    given = n_items
    try:
        n_items = float(n_items)
    except OverflowError:  # an integer beyond a float (10**400 samples)
        n_items = math.inf
    need = n_items * float(bytes_per_item)
    limit = memory_limit()
    if not need <= limit:
        if math.isinf(n_items) and isinstance(given, numbers.Integral):
            number_text = f"about 1e{len(str(abs(int(given)))) - 1}"
        else:
            number_text = f"{n_items:.4g}" if not n_items < 1e6 else f"{int(n_items)}"
        amount = f"about {size_text(need)}" if math.isfinite(need) else "unbounded memory"
        raise ValueError(
            f"{what} would need {amount} (for {number_text} {items}), more than the limit "
            f"of {size_text(limit)}; {hint + ', or ' if hint else ''}raise the limit with "
            "RAILSS_MAX_MEMORY (e.g. 8G) or railss --max-memory")


def check_conditioning(a0, a1, v):
    """Refuse speeds at which the poles of ``A(v) = A_0 + A_1 / v`` are rounding noise.

    The eigenvalues of a matrix carry an absolute rounding error of about ``eps ||A||``
    (the backward-stable QR algorithm); when that exceeds :data:`ROUNDING_LIMIT` the sign of
    the growth rate, which decides stability, means nothing. Extreme parameters cause it: a
    mass near zero or a stiffness of 1e16 N/m and more (docs/stability.md).
    """
    v = np.atleast_1d(v)
    norm0, norm1 = np.linalg.norm(a0, 1), np.linalg.norm(a1, 1)
    if not (math.isfinite(norm0) and math.isfinite(norm1)):
        raise ValueError("the model's matrices are not finite: a mass or inertia is too small "
                         "or a stiffness, damping or creep coefficient too large for a float")
    worst = float(v.min())
    error = _EPS * (norm0 + norm1 / worst)
    if not error <= ROUNDING_LIMIT:
        raise ValueError(
            f"the model is ill-conditioned at {worst:g} m/s: its largest rate ||A(v)|| = "
            f"{error / _EPS:.3g} 1/s puts a rounding error of about {error:.3g} 1/s on every "
            f"pole, above the {ROUNDING_LIMIT:g} 1/s at which stability can still be decided; "
            "check the parameters for a mass or inertia near zero or a stiffness, damping or "
            "creep coefficient far beyond physical values")


def check_samples(x, eta, rows, name, minimum, labels=("distance", "alignment"), unit=("m", 1.0)):
    """Sampled-profile discipline (track profiles, wheel and rail profile files): an error
    naming the first offending row (``labels`` name the two columns, ``unit`` is how the
    first is printed: name and scale from metres)."""
    first, second = labels
    if x.ndim != 1 or eta.shape != x.shape:
        raise ValueError(f"{name}: {first}s and {second}s must be 1-D of equal length, got "
                         f"shapes {x.shape} and {eta.shape}")
    if x.size < minimum:
        raise ValueError(f"{name}: too short: a profile needs at least {minimum} points, "
                         f"got {x.size}")
    for label, values in ((first, x), (second, eta)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{name}: non-finite {label} {float(values[bad[0]])!r} at "
                             f"{rows[bad[0]]}")
    step = np.diff(x)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        k = bad[0] + 1
        what = f"duplicated {first}" if step[bad[0]] == 0 else f"{first}s not sorted:"
        symbol, scale = unit
        raise ValueError(f"{name}: {what} {x[k] * scale:g} {symbol} at {rows[k]} after "
                         f"{x[k - 1] * scale:g} {symbol} at {rows[k - 1]}; {first}s must be "
                         f"strictly increasing")


def wavenumber_band(band):
    """``(Omega_low, Omega_high)`` [rad/m] of a wavelength band ``(shortest, longest)`` [m]."""
    message = f"band must be (shortest, longest) wavelength [m], got {show(band)}"
    if isinstance(band, (str, bytes)):
        raise ValueError(message)
    try:
        shortest, longest = band
    except (TypeError, ValueError):
        raise ValueError(message) from None
    if any(isinstance(b, (bool, np.bool_)) or not isinstance(b, numbers.Real)
           for b in (shortest, longest)):
        raise ValueError(message)
    shortest, longest = float(shortest), float(longest)
    if not (math.isfinite(longest) and 0 < shortest < longest):
        raise ValueError(f"band must be (shortest, longest) wavelength [m] with "
                         f"0 < shortest < longest, got {band!r}")
    return 2 * np.pi / longest, 2 * np.pi / shortest


def psd_values(psd, wavenumbers, who="track PSD"):
    """``psd(wavenumbers)`` checked: one finite value >= 0 [m^2/(rad/m)] per wavenumber.

    The one check of a user's PSD callable (:func:`railss.random_profile`, and
    :func:`railss.rms_response` and :func:`railss.ride_index` through their integrals).

    Parameters
    ----------
    psd : callable
        S(Omega), one-sided, Omega [rad/m], S [m^2/(rad/m)], called once on the array.
    wavenumbers : ndarray
        Spatial wavenumbers Omega [rad/m], 1-D.
    who : str
        Who asks, for the message.

    Returns
    -------
    ndarray of float
        S at each wavenumber.

    Raises
    ------
    ValueError
        A value that is negative, NaN or infinite (naming the first such wavenumber and its
        wavelength), or not one value per wavenumber.
    """
    wavenumbers = np.asarray(wavenumbers, dtype=float)
    try:
        values = np.asarray(psd(wavenumbers), dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{who}: the PSD must return one real value [m^2/(rad/m)] per "
                         f"wavenumber of an array [rad/m]; it raised {error!r}") from None
    if values.shape != wavenumbers.shape:
        raise ValueError(f"{who}: the PSD must return one value [m^2/(rad/m)] per wavenumber: "
                         f"got shape {values.shape} for {wavenumbers.size} wavenumbers")
    bad = np.flatnonzero(~(np.isfinite(values) & (values >= 0)))
    if bad.size:
        k = bad[0]
        raise ValueError(f"{who}: the PSD must be finite and >= 0 [m^2/(rad/m)], got "
                         f"S = {float(values[k])!r} at Omega = {wavenumbers[k]:.6g} rad/m "
                         f"(wavelength {2 * np.pi / wavenumbers[k]:.6g} m)"
                         + (f", and at {bad.size - 1} more wavenumbers" if bad.size > 1 else ""))
    return values
