"""One pole, one name (issue 16, item 1): a mode's label comes from its own eigenvector by one
function (docs/stability.md, "The labelling rule"), the same in the modes table, the locus,
the damping plot, the sweep and the critical speed, whatever the speed range or the caller.
"""

import dataclasses

import matplotlib
import numpy as np
import pytest

import railss
from railss.vehicle_file import load_vehicle, preset_names

matplotlib.use("Agg")

_GROUPS = {"c": "carbody", "b": "bogie", "w": "wheelset"}
_MOTIONS = {"y": "lateral", "psi": "yaw", "phi": "roll"}


def _row(table, pole):
    """The row of a modes table whose pole is nearest ``pole`` (either member of a pair)."""
    frame = table.to_pandas()
    pole = complex(pole.real, abs(pole.imag))
    return frame.loc[(frame["pole"] - pole).abs().idxmin()]


def _locus_label(locus, speed, pole):
    """The locus's label of its pole nearest ``pole`` at ``speed`` (the locus's table)."""
    frame = locus.to_pandas()
    frame = frame[frame["speed"] == speed]
    assert len(frame), f"{speed} m/s is not on the locus's grid"
    return frame.loc[(frame["pole"] - pole).abs().idxmin()]


@pytest.mark.parametrize("speed", [48.79, 60.99])
def test_a_pole_has_one_label_in_table_locus_damping_plot_and_critical_speed(speed):
    # 48.79 m/s: the seed report's section 5 called the least-damped pair (2.61 Hz) "wheelset
    # hunting", its damping plot "bogie hunting, in phase"
    critical = railss.critical_speed("seed")
    table = railss.modes("seed", speed)
    frame = table.to_pandas()
    locus = railss.pole_locus(
        "seed", np.union1d(np.linspace(1.0, 150.0, 150), [speed, critical.speed]))
    for row in frame.itertuples():
        at = _locus_label(locus, speed, row.pole)
        assert at["label"] == row.label, (
            f"at {speed} m/s the table calls the {row.frequency_hz:.3f} Hz pole {row.label!r}, "
            f"the locus {at['label']!r}")
    # the damping plot's legend names a branch by its label where it matters (its first
    # unstable speed): for the least-damped (hunting) branch, the table's label here too
    least = frame.loc[frame["damping_ratio"].idxmin()]
    branch = int(_locus_label(locus, speed, least["pole"])["branch"])
    assert locus.labels[branch] == least["label"]
    figure = railss.stability_plot.damping_plot(locus, max_damping=0.1)
    texts = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    assert f"branch {branch}: {least['label']}" in texts, texts
    # the critical speed names its pole as the table and the locus do at that speed
    pole = 2j * np.pi * critical.frequency
    assert critical.mode == _row(railss.modes("seed", critical.speed), pole)["label"]
    assert critical.mode == _locus_label(locus, critical.speed, pole)["label"]
    for crossing in critical.crossings.to_pandas().itertuples():
        assert crossing.mode == _row(railss.modes("seed", crossing.speed), crossing.pole)["label"]


def test_the_conicity_sweep_keeps_the_label_of_a_pole_that_keeps_its_frequency():
    # the crossing pole stays at 3.21 Hz over gamma 0.15-0.25; the old rule switched its
    # label from "bogie hunting, in phase" to "wheelset hunting" at 0.20
    vehicle = load_vehicle("seed")
    values = np.linspace(0.15, 0.25, 11)
    sweep = railss.critical_speed_sweep(vehicle, "gamma", values).to_pandas()
    assert np.ptp(sweep["frequency"]) < 0.01
    for value, speed, frequency, mode in zip(values, sweep["critical_speed"], sweep["frequency"],
                                             sweep["mode"]):
        variant = dataclasses.replace(vehicle, gamma=float(value))
        assert mode == _row(railss.modes(variant, speed), 2j * np.pi * frequency)["label"]
    assert set(sweep["mode"]) == {"bogie hunting, in phase"}, list(sweep["mode"])


def _agrees(label, dominant):
    """The body group (and motion, where the label names one) of ``dominant`` in ``label``."""
    motion, body = dominant.split("_")
    group = _GROUPS[body[0]]
    if "yaw damper" in label:  # a stroke's own mode names no body
        return True
    if group not in label:
        return False
    named = [m for m in _MOTIONS.values() if m in label]
    if "sway" in label:
        return _MOTIONS[motion] in ("lateral", "roll")
    if "hunting" in label:
        return _MOTIONS[motion] in ("lateral", "yaw")
    return named == [_MOTIONS[motion]]


@pytest.mark.parametrize("name", preset_names())
def test_every_label_agrees_with_its_dominant_coordinate(name):
    wrong = []
    for speed in (10.0, 30.0, 50.0, 80.0, 120.0):
        for row in railss.modes(name, speed).to_pandas().itertuples():
            if not _agrees(row.label, row.dominant):
                wrong.append(f"{speed:g} m/s, {row.frequency_hz:.3f} Hz: {row.label!r} with "
                             f"dominant {row.dominant} ({row.dominant_share:.2f})")
    assert not wrong, "\n".join(wrong)


def test_the_label_of_a_pole_does_not_depend_on_the_speed_range_of_the_locus():
    narrow = railss.pole_locus("seed", np.arange(5.0, 120.25, 0.5))
    wide = railss.pole_locus("seed", np.arange(1.0, 150.25, 0.5))
    a, b = narrow.to_pandas(), wide.to_pandas()
    b = b[b["speed"].isin(a["speed"])]
    differ = []
    for speed, rows in a.groupby("speed"):
        other = b[b["speed"] == speed]
        for pole, label in zip(rows["pole"], rows["label"]):
            match = other.loc[(other["pole"] - pole).abs().idxmin()]
            if match["label"] != label:
                differ.append(f"{speed:g} m/s, {abs(pole) / 2 / np.pi:.3f} Hz: {label!r} over "
                              f"5-120 m/s, {match['label']!r} over 1-150 m/s")
    assert not differ, "\n".join(differ[:10]) + f"\n... {len(differ)} in all"
