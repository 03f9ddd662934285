"""Temporary: resolve wheel-rail settings from keywords (replaced by the [wheel_rail] table)."""
from ..vehicle_file import load_vehicle


def resolve(vehicle, keywords):
    kw = dict(keywords)
    table = None
    return dict(creep_law=kw.pop("creep_law", "johnson-vermeulen"), friction=kw.pop("friction", None),
                flange_clearance=kw.pop("flange_clearance"), flange_stiffness=kw.pop("flange_stiffness"),
                table=table)
