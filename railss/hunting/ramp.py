"""The ramp-down test (work in progress)."""

__all__ = ["RampDown", "ramp_down"]


class RampDown:
    pass


def ramp_down(vehicle, v_start=None, v_end=None, rate=1.0, disturbance=None, **wheel_rail):
    raise NotImplementedError
