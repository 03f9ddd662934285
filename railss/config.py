"""Default values of railss, in one place (python-control's ``control.config.defaults``).

Every default that more than one part of railss needs (the study and report choices, the
command line's ranges) is read from :data:`defaults` when it is used, so a change here, or
through :func:`set_defaults`, reaches the study, the report and the command line alike::

    >>> import railss
    >>> railss.set_defaults("study", n_speeds=60)     # doctest: +SKIP
    >>> railss.reset_defaults()                       # doctest: +SKIP

Keys are ``"topic.name"``:

``critical_speed.*``
    The search of :func:`railss.critical_speed`: ``v_min``, ``v_max`` [m/s], ``tol`` [m/s],
    ``n_grid`` (grid speeds of the grid method), ``method`` (``"auto"``, ``"exact"`` or
    ``"grid"``) and ``exact_max_states`` (the largest state count ``"auto"`` solves exactly).
    The function reads them when an argument is left out; :func:`railss.pole_locus` and
    :func:`railss.solve_parameter` read ``tol`` [m/s] too.
``sensitivity.*``
    :func:`railss.sensitivity`: ``rel_step`` [-], the relative step ``h`` of the central
    differences, and ``tol`` [m/s], the tolerance of each critical speed (small, since
    differences of them are taken).
``parameter_study.*``
    ``n_grid``: the grid speeds of each variant's critical-speed search in
    :func:`railss.parameter_study` (the grid method, refined by Newton's method);
    ``nonlinear_above`` [-]: the top of each variant's continuation in a nonlinear study, as a
    multiple of its linear critical speed (the single call's is 1.2).
``study.*``
    The choices of :class:`railss.StabilityStudy` and so of the report: ``v_range`` [m/s] and
    ``n_speeds`` (speed grid), ``gamma_range`` [-] and ``n_conicities`` (conicity grid),
    ``bode_hz`` (lowest [Hz], highest [Hz], count, log-spaced), ``duration`` [s] of each time
    response, ``growth_limit`` [-], ``track`` (class of the random input and ride index),
    ``track_seed``, ``nonlinear_evaluations`` (the work limit of the nonlinear hunting's
    continuation, in right-hand sides: :func:`railss.limit_cycles`'s ``max_evaluations``).
``track.*``
    The track of :mod:`railss.track` and :mod:`railss.response`: ``band`` (shortest, longest
    wavelength [m]) of :func:`railss.random_profile`, :meth:`railss.track.TrackPSD.variance`,
    :func:`railss.rms_response` and :func:`railss.ride_index`; ``length`` [m], the period of
    a :func:`railss.random_profile`; ``points_per_wavelength``, its default grid step ``dx``
    as a fraction of the shortest wavelength.
``simulate.*``
    The default time step of :func:`railss.simulate` (:func:`railss.response.default_dt`):
    ``samples_per_wavelength``, samples per period of the shortest track wavelength, and
    ``pole_step``, the largest step in time constants ``1/|p|`` of the fastest pole.
``nonlinear.*``
    The nonlinear vehicle's simulation (:func:`railss.simulate_nonlinear`, docs/nonlinear.md
    "Simulation"): ``method`` (``"odeint"``, scipy's LSODA, or a method of ``solve_ivp``),
    ``rtol``, ``atol``, and
    ``derailment`` [m], how far beyond its flange clearance a wheelset has climbed the rail.
``ramp_down.*``
    The ramp-down test (:func:`railss.ramp_down`): ``start`` (the start speed over the linear
    critical speed), ``end`` (the end speed over the start), ``threshold`` [m] (the amplitude
    below which the vehicle does not hunt), ``settle`` [s] (the time at the start speed).
``limit_cycles.*``
    The continuation of limit cycles (:func:`railss.limit_cycles`,
    :func:`railss.nonlinear_critical_speed`, docs/limit_cycles.md): ``max_points``, the points at
    most per branch, and ``range_above``, the nonlinear critical speed's default top speed over
    the linear critical speed.
``sobol.*``
    The confidence intervals of :func:`railss.sobol_indices` and :func:`railss.sobol_analysis`:
    ``conf_level`` [-] and ``num_resamples`` (bootstrap resamples).
``contact.*``
    The wheel/rail pair of :mod:`railss.contact` (:func:`railss.contact_geometry`,
    :func:`railss.contact_parameters`, ``railss conicity`` and a vehicle file's ``[contact]``
    table, through :data:`railss.contact.PAIR_DEFAULTS`): the ``wheel`` and ``rail`` profiles
    of :func:`railss.contact_parameters` and ``railss conicity`` ("S1002", "60E1"), rail
    ``inclination`` [-] (a tangent,
    1:40), track ``gauge`` [m] (14 mm below the rail tops), wheelset ``flange_back`` distance
    [m], ``amplitude`` [m] of the equivalent conicity and ``c_g``, rolling radius ``r0`` [m] of
    the profile geometry (a vehicle file's pair takes the vehicle's ``wheelset.r0`` instead),
    and steel's Young's modulus ``E`` [Pa] and Poisson's ratio ``nu`` [-] (Hertz, Kalker).
``report.*``
    Presentation: ``dpi`` of the PNG figures, ``n_modes_shown`` (rows per mode table),
    ``n_sensitivity_shown`` (bars of the tornado chart).
``cli.*``
    Command-line defaults that belong to no function: ``locus_n_speeds``, ``sweep_values``.
"""

import copy
import difflib

__all__ = ["defaults", "reset_defaults", "set_defaults"]

_DEFAULTS = {
    "critical_speed.v_min": 1.0,
    "critical_speed.v_max": 150.0,
    "critical_speed.tol": 1e-3,
    "critical_speed.n_grid": 8,
    # "auto": the exact crossings for vehicles of at most exact_max_states states, else the
    # grid search (docs/stability.md, "Critical speed").
    "critical_speed.method": "auto",
    "critical_speed.exact_max_states": 40,

    # Central differences of the critical speed: h = 1 % and each speed to 1e-6 m/s, so that
    # the rounding of the searches stays far below the differences.
    "sensitivity.rel_step": 0.01,
    "sensitivity.tol": 1e-6,

    # Parameter studies: the grid of each variant's critical-speed search (grid method).
    "parameter_study.n_grid": 24,
    # ... and the top of each variant's continuation over its linear critical speed: the
    # stable cycles climbing past the fold cost most of a continuation and change nothing.
    "parameter_study.nonlinear_above": 1.05,

    "study.v_range": (1.0, 150.0),
    "study.n_speeds": 150,
    "study.gamma_range": (0.02, 0.40),
    "study.n_conicities": 39,
    # Dense enough that the phase of the delayed wheelset inputs (up to 2 pi f tau,
    # tau = 2 (l + a) / v) unwraps at 50 Hz.
    "study.bode_hz": (0.1, 50.0, 2400),
    "study.duration": 8.0,
    # Where the vehicle is unstable a time response stops when its fastest growing mode,
    # exp(growth_rate * t), has grown by this factor: the linear model means nothing beyond.
    "study.growth_limit": 100.0,
    "study.track": "fra5",
    "study.track_seed": 2026,  # reproducible random track of the time responses
    # the section Nonlinear hunting: its continuation stops after this many right-hand sides
    # (the seed coach's whole branch takes 440 000, about 30 s; a contact table's far more)
    "study.nonlinear_evaluations": 1_000_000,

    # docs/response.md "PSD convention"
    "track.band": (1.0, 120.0),
    "track.length": 5000.0,
    # dx = shortest / 32: the periodic spline's error below 1e-5 of the RMS
    "track.points_per_wavelength": 32,
    # 40 samples per shortest wavelength: the linear input interpolation changes a sine's
    # amplitude by (w dt)^2 / 12 < 0.2 %; half a time constant of the fastest pole.
    "simulate.samples_per_wavelength": 40,
    "simulate.pole_step": 0.5,

    # the nonlinear vehicle's simulation (docs/nonlinear.md "Simulation"): scipy's solve_ivp
    # method and tolerances, and how far beyond its flange clearance a wheelset has derailed
    "nonlinear.method": "odeint",
    "nonlinear.rtol": 1e-6,
    "nonlinear.atol": 1e-8,
    "nonlinear.derailment": 0.02,
    # the ramp-down test (docs/nonlinear.md "The ramp-down test"): the start speed over the
    # linear critical speed, the end speed over the start, the amplitude below which the
    # vehicle does not hunt [m], the time at the start speed before the ramp [s]
    "ramp_down.start": 1.1,
    "ramp_down.end": 0.3,
    "ramp_down.threshold": 5e-4,
    "ramp_down.settle": 5.0,
    # the continuation of limit cycles (docs/limit_cycles.md): points at most per branch, and
    # the nonlinear critical speed's top speed over the linear critical speed
    "limit_cycles.max_points": 200,
    "limit_cycles.range_above": 1.2,
    "sobol.conf_level": 0.95,
    "sobol.num_resamples": 200,

    # The wheel/rail pair (docs/contact.md sections 2 and 5).
    "contact.wheel": "S1002",
    "contact.rail": "60E1",
    "contact.inclination": 1 / 40,
    "contact.gauge": 1.435,
    "contact.flange_back": 1.360,
    "contact.amplitude": 3e-3,
    "contact.r0": 0.46,
    "contact.E": 210e9,
    "contact.nu": 0.3,

    "report.dpi": 110,
    "report.n_modes_shown": 8,
    "report.n_sensitivity_shown": 14,

    "cli.locus_n_speeds": 300,
    "cli.sweep_values": "0.02:0.40:20",
}

#: The current defaults, ``{"topic.name": value}``; change with :func:`set_defaults`.
defaults = copy.deepcopy(_DEFAULTS)


def reset_defaults():
    """Restore every default to railss's own value."""
    defaults.clear()
    defaults.update(copy.deepcopy(_DEFAULTS))


def set_defaults(topic, **keywords):
    """Change the defaults of one topic, e.g. ``set_defaults("study", n_speeds=60)``.

    Parameters
    ----------
    topic : str
        The part before the dot of a key of :data:`defaults`: ``"critical_speed"``,
        ``"sensitivity"``, ``"parameter_study"``, ``"study"``, ``"track"``, ``"simulate"``,
        ``"sobol"``, ``"contact"``, ``"report"`` or ``"cli"``.
    **keywords
        New values, by name within the topic (the units of :data:`defaults`).

    Raises
    ------
    KeyError
        An unknown topic or name (the message suggests the closest key).
    """
    for name, value in keywords.items():
        key = f"{topic}.{name}"
        if key not in defaults:
            close = difflib.get_close_matches(key, list(defaults), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise KeyError(f"unknown default {key!r}{hint} (keys: {', '.join(defaults)})")
        defaults[key] = value
