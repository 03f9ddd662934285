"""The vehicle model: the bodies and suspension, a wheel-rail force law, their assembly.

Modules, each importing only those above it:

:mod:`railss.model.bodies`
    The generalised coordinates of each layout, the mass matrix, the suspension and the yaw
    damper strokes (:class:`Bodies`, :func:`body_model`): everything but the wheel-rail forces.
:mod:`railss.model.wheel_rail`
    The linear wheel-rail force law (:class:`LinearWheelRail`, :func:`linear_wheel_rail`) on
    a :class:`Bodies`; its docstring says what a force law provides.
:mod:`railss.model.linear`
    The linear model (:class:`LinearModel`, :func:`linear_model`, :func:`state_space`): the
    bodies closed by the linear force law, the state space affine in ``1/v``.
:mod:`railss.model.nonlinear`
    The nonlinear wheel-rail force law (:class:`NonlinearWheelRail`): saturating creep,
    contact geometry tables, the flange (docs/nonlinear.md).
:mod:`railss.model.nonlinear_system`
    The bodies closed by the nonlinear force law (:class:`NonlinearModel`), with its exact
    Jacobian, and as a python-control ``NonlinearIOSystem`` (:func:`nonlinear_system`).
"""

from .bodies import COORDINATES, Bodies, body_model, layout_coordinates
from .wheel_rail import LinearWheelRail, linear_wheel_rail
from .linear import LinearModel, linear_model, state_space
from .nonlinear import CREEP_LAWS, NonlinearWheelRail, creep_saturation, nonlinear_wheel_rail
from .nonlinear_system import NonlinearModel, VehicleIOSystem, nonlinear_model, nonlinear_system

__all__ = ["COORDINATES", "Bodies", "LinearModel", "LinearWheelRail", "body_model",
           "layout_coordinates", "linear_model", "linear_wheel_rail", "state_space", "CREEP_LAWS",
           "NonlinearWheelRail", "creep_saturation", "nonlinear_wheel_rail", "NonlinearModel",
           "VehicleIOSystem", "nonlinear_model", "nonlinear_system"]
