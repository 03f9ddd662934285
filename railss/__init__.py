"""railss: lateral dynamics and hunting stability of railway vehicles.

The vehicle is a linear multibody model (docs/model.md) built as a python-control state space
parameterised by speed. Data flows one way, each layer importing only those below it
(docs/architecture.md)::

    vehicle, contact -> vehicle_file -> model -> track -> stability, response -> studies
        -> plots -> report, study files -> command line

Every public name is importable from here; :data:`_API` below says which module defines it
(README.md's API table is the same list). Results are objects with ``.to_pandas()`` and
``.plot()``; every ``*_plot(..., ax=None)`` returns its matplotlib Figure.
"""

__version__ = "0.1.0"

import importlib

#: The public names, by the module that defines them. ``import railss`` loads none of these
#: modules: each is imported when one of its names is first used (PEP 562), so that
#: ``import railss.vehicle`` loads the vehicle layer alone and a command's ``--help`` does not
#: wait for python-control and matplotlib.
_API = {
    "vehicle": ("Vehicle", "VehicleError"),
    "vehicle_file": ("load_vehicle", "preset_names", "vehicle_from_dict"),
    "model": ("LinearModel", "linear_model", "state_space", "nonlinear_system",
              "creep_saturation"),
    "stability": ("poles", "growth_rate", "is_stable", "pole_locus", "modes", "critical_speed",
                  "hopf_crossings", "critical_speed_sweep", "stability_map", "solve_parameter",
                  "sensitivity", "critical_speed_amplitude", "CriticalSpeed", "PoleLocus",
                  "StabilityMap"),
    "track": ("periodic_profile", "random_profile", "read_profile", "track_psd",
              "wheelset_inputs"),
    "response": ("frequency_response", "simulate", "rms_response", "ride_index",
                 "sperling_index", "UnstableWarning", "simulate_nonlinear", "DerailmentError"),
    "contact": ("wheel_profile", "rail_profile", "read_profile_csv", "contact_geometry",
                "equivalent_conicity", "hertz_ellipse", "kalker_coefficients",
                "creep_coefficients", "contact_parameters"),
    "contact.table": ("read_contact_table", "contact_table", "ContactTable"),
    "nonlinear_settings": ("wheel_rail_settings", "WheelRailSettings"),
    "hunting": ("ramp_down", "RampDown", "limit_cycles", "LimitCycles", "nonlinear_critical_speed",
                "NonlinearCriticalSpeed"),
    "study": ("StabilityStudy", "StabilityResults", "speed_grid", "conicity_grid"),
    "designs": ("factorial_design", "sample_design"),
    "variants": ("parameter_study",),
    "sobol": ("sobol_indices", "sobol_analysis"),
    "stability_plot": ("pole_locus_plot", "pole_map_plot", "damping_plot", "critical_speed_plot",
                       "critical_speed_sweep_plot", "stability_map_plot", "sensitivity_plot"),
    "response_plot": ("track_bode_plot", "time_response_plot"),
    "contact_plot": ("contact_geometry_plot", "equivalent_conicity_plot",
                     "critical_speed_amplitude_plot", "profile_plot"),
    "hunting_plot": ("ramp_down_plot", "bifurcation_plot", "limit_cycle_plot"),
    "variants_plot": ("critical_speed_histogram_plot", "critical_speed_scatter_plot",
                      "sobol_indices_plot"),
    "report_html": ("report", "write_report", "ReportError"),
    "study_file": ("load_study_spec", "study_report"),
    "config": ("defaults", "set_defaults", "reset_defaults"),
}
_MODULE_OF = {name: module for module, names in _API.items() for name in names}
#: Every module of the package, also reachable as ``railss.<module>``.
_MODULES = tuple(_API) + ("cli", "_validate", "_files", "_dense", "_progress")

__all__ = list(_MODULE_OF)

#: Names that railss exported before its public surface became the API table (issue 15), and
#: the module that holds them now: asking railss for one says where it went.
_MOVED = {
    **dict.fromkeys(('ContactGeometry', 'Profile', 'profile_names',), "contact"),
    **dict.fromkeys(('KALKER_TABLE',), "contact.creep"),
    **dict.fromkeys(('DISTRIBUTIONS', 'METHODS',), "designs"),
    **dict.fromkeys(('COORDINATES', 'layout_coordinates',), "model"),
    **dict.fromkeys(('MARKER',), "report_html"),
    **dict.fromkeys(('CARBODY_OUTPUTS', 'POLE_STEP', 'SAMPLES_PER_WAVELENGTH', 'WHEELSET_OUTPUTS', 'default_dt', 'sperling_weight', 'track_delays',), "response"),
    **dict.fromkeys(('bode_gain_phase', 'describe_output', 'output_unit', 'seed_critical_plot', 'seed_time_plot',), "response_plot"),
    **dict.fromkeys(('damping_ratio',), "stability"),
    **dict.fromkeys(('TIME_OUTPUTS',), "study"),
    **dict.fromkeys(('StudySpec',), "study_file"),
    **dict.fromkeys(('DEFAULT_BAND', 'MIN_POINTS', 'RandomProfile', 'SampledProfile', 'SinusoidalProfile', 'TrackPSD', 'TrackProfile', 'psd_names',), "track"),
    **dict.fromkeys(('RESULT_COLUMNS',), "variants"),
    **dict.fromkeys(('CONTACT_DERIVED', 'LAYOUTS', 'OPTIONAL_PARAMETERS', 'OPTIONAL_TABLES', 'PARAMETER_GROUPS', 'PARAMETER_UNITS', 'parameter_names',), "vehicle"),
}


def __getattr__(name):
    if name in _MODULE_OF:
        value = getattr(importlib.import_module(f"{__name__}.{_MODULE_OF[name]}"), name)
    elif name in _MODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    elif name in _MOVED:
        raise AttributeError(f"railss.{name} is not in railss's API table (README.md): import "
                             f"it from railss.{_MOVED[name]}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # imported once
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_MODULES))
