"""railss: lateral dynamics and hunting stability of railway vehicles.

The vehicle is a linear multibody model (docs/model.md) built as a python-control state space
parameterised by speed. Data flows one way::

    vehicle -> model -> stability / response -> plots -> report

Vehicle parameters (:mod:`railss.vehicle`)
    Vehicle, VehicleError, PARAMETER_GROUPS
Loading vehicles (:mod:`railss.vehicle_file`)
    load_vehicle, preset_names, vehicle_from_dict
The model (:mod:`railss.model`)
    linear_model, state_space, layout_coordinates, COORDINATES
Stability (:mod:`railss.stability`)
    poles, growth_rate, is_stable, pole_locus, modes, critical_speed, hopf_crossings,
    critical_speed_sweep, stability_map, solve_parameter, sensitivity
Track (:mod:`railss.track`)
    periodic_profile, random_profile, read_profile, track_psd, wheelset_inputs
Response (:mod:`railss.response`)
    frequency_response, simulate, rms_response, ride_index, sperling_index, UnstableWarning
Parameter studies (:mod:`railss.designs`, :mod:`railss.variants`, :mod:`railss.sobol`)
    factorial_design, sample_design, parameter_study, sobol_analysis, sobol_indices
Study files (:mod:`railss.study_file`)
    StudySpec, load_study_spec, study_report
Plots (:mod:`railss.stability_plot`, :mod:`railss.response_plot`)
    pole_locus_plot, pole_map_plot, damping_plot, critical_speed_sweep_plot,
    stability_map_plot, sensitivity_plot, track_bode_plot, time_response_plot
Contact from geometry (:mod:`railss.contact`, plots in :mod:`railss.contact_plot`)
    wheel_profile, rail_profile, read_profile_csv, contact_geometry, equivalent_conicity,
    hertz_ellipse, kalker_coefficients, creep_coefficients, contact_parameters,
    critical_speed_amplitude; contact_geometry_plot, equivalent_conicity_plot,
    critical_speed_amplitude_plot, profile_plot
The study (:mod:`railss.study`): every number of the report, as data
    StabilityStudy, StabilityResults, speed_grid, conicity_grid
The report (:mod:`railss.report_html`): a study's results rendered
    report, write_report, ReportError
Defaults (:mod:`railss.config`)
    defaults, set_defaults, reset_defaults
Plots of parameter studies (:mod:`railss.variants_plot`)
    critical_speed_histogram_plot, critical_speed_scatter_plot, sobol_indices_plot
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
    "model": ("LinearModel", "linear_model", "state_space"),
    "stability": ("poles", "growth_rate", "is_stable", "pole_locus", "modes", "critical_speed",
                  "hopf_crossings", "critical_speed_sweep", "stability_map", "solve_parameter",
                  "sensitivity", "critical_speed_amplitude", "CriticalSpeed", "PoleLocus",
                  "StabilityMap"),
    "track": ("periodic_profile", "random_profile", "read_profile", "track_psd",
              "wheelset_inputs"),
    "response": ("frequency_response", "simulate", "rms_response", "ride_index",
                 "sperling_index", "UnstableWarning"),
    "contact": ("wheel_profile", "rail_profile", "read_profile_csv", "contact_geometry",
                "equivalent_conicity", "hertz_ellipse", "kalker_coefficients",
                "creep_coefficients", "contact_parameters"),
    "study": ("StabilityStudy", "StabilityResults", "speed_grid", "conicity_grid"),
    "designs": ("factorial_design", "sample_design"),
    "variants": ("parameter_study",),
    "sobol": ("sobol_indices", "sobol_analysis"),
    "stability_plot": ("pole_locus_plot", "pole_map_plot", "damping_plot",
                       "critical_speed_sweep_plot", "stability_map_plot", "sensitivity_plot"),
    "response_plot": ("track_bode_plot", "time_response_plot"),
    "contact_plot": ("contact_geometry_plot", "equivalent_conicity_plot",
                     "critical_speed_amplitude_plot", "profile_plot"),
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


def __getattr__(name):
    if name in _MODULE_OF:
        value = getattr(importlib.import_module(f"{__name__}.{_MODULE_OF[name]}"), name)
    elif name in _MODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # imported once
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_MODULES))
