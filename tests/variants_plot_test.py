"""Plots of parameter studies: they draw the results, and their tables as read back from CSV
(the same figure), with units."""

import io

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import railss
from railss.sobol import SobolIndices
from railss.variants import ParameterStudy


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _from_csv(frame):
    return pd.read_csv(io.StringIO(frame.to_csv(index=False)))  # no attrs survive


@pytest.fixture(scope="module")
def table():
    rng = np.random.default_rng(0)
    gamma, c_sy = rng.uniform(0.05, 0.3, 50), rng.uniform(1e4, 4e4, 50)
    speed = 6.0 / gamma + c_sy / 1e4
    status = np.where(np.arange(50) < 47, "critical", "stable")
    return pd.DataFrame({"gamma": gamma, "k_px=k_py": c_sy,
                         "critical_speed": np.where(status == "critical", speed, np.nan),
                         "status": status})


def test_histogram_counts_the_variants_and_names_the_rest(table):
    fig = railss.critical_speed_histogram_plot(_from_csv(table))
    ax = fig.axes[0]
    assert isinstance(fig, Figure) and ax.get_xlabel() == "critical speed [m/s]"
    assert sum(p.get_height() for p in ax.patches) == 47
    assert "3 stable" in ax.get_title()
    median = np.median(table["critical_speed"].dropna())
    assert any(np.isclose(line.get_xdata()[0], median) for line in ax.lines)


def test_scatter_has_a_panel_per_parameter_with_its_unit(table):
    fig = railss.critical_speed_scatter_plot(_from_csv(table), ["gamma", "k_px=k_py"])
    labels = [ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()]
    assert labels[:2] == ["gamma [-]", "k_px=k_py [N/m]"]
    assert len(fig.axes[0].collections[0].get_offsets()) == 47


def test_sobol_bars_with_their_intervals():
    indices = pd.DataFrame({"parameter": ["gamma", "c_sy"], "S1": [0.8, 0.1],
                            "S1_conf": [0.05, 0.02], "ST": [0.85, 0.12],
                            "ST_conf": [0.04, 0.03]})
    fig = railss.sobol_indices_plot(_from_csv(indices))
    ax = fig.axes[0]
    widths = sorted(round(p.get_width(), 6) for p in ax.patches)
    assert widths == [0.1, 0.12, 0.8, 0.85]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["c_sy [N s/m]", "gamma [-]"]
    assert "Sobol' index [-]" in ax.get_xlabel()


def drawn(figure):
    """What a figure shows: per axes its title, labels, tick labels, legend, lines, bars and
    points."""
    out = []
    for ax in figure.axes:
        legend = ax.get_legend()
        out.append((ax.get_title(), ax.get_xlabel(), ax.get_ylabel(),
                    [t.get_text() for t in ax.get_yticklabels()],
                    [t.get_text() for t in legend.get_texts()] if legend else [],
                    [line.get_xydata().tolist() for line in ax.lines],
                    [(p.get_x(), p.get_y(), p.get_width(), p.get_height()) for p in ax.patches],
                    [c.get_offsets().tolist() for c in ax.collections]))
    return out


def test_a_study_result_plots_as_its_csv(table):
    study = ParameterStudy(table, vehicle="seed", computed=50, resumed=0)
    assert len(study) == 50 and study["status"].eq("critical").sum() == 47
    frame = study.to_pandas()
    assert not frame.attrs and frame is not study.table
    pd.testing.assert_frame_equal(frame, table)
    fig = study.plot()
    assert isinstance(fig, Figure) and fig.axes[0].get_xlabel() == "critical speed [m/s]"
    assert fig.axes[0].get_ylabel() == "variants"
    assert drawn(fig) == drawn(railss.critical_speed_histogram_plot(_from_csv(frame)))
    scatter = railss.critical_speed_scatter_plot(study, ["gamma", "k_px=k_py"])
    assert drawn(scatter) == drawn(railss.critical_speed_scatter_plot(
        _from_csv(frame), ["gamma", "k_px=k_py"]))


def test_the_plots_take_ax(table):
    fig, ax = plt.subplots()
    assert railss.critical_speed_histogram_plot(table, ax=ax) is fig and ax.patches
    fig, axes = plt.subplots(1, 2)
    assert railss.critical_speed_scatter_plot(table, ["gamma", "k_px=k_py"], ax=axes) is fig
    assert axes[1].get_xlabel() == "k_px=k_py [N/m]" and axes[0].collections
    with pytest.raises(ValueError, match="one Axes per parameter"):
        railss.critical_speed_scatter_plot(table, ["gamma"], ax=axes)
    fig, ax = plt.subplots()
    indices = pd.DataFrame({"parameter": ["gamma"], "S1": [0.8], "S1_conf": [0.05],
                            "ST": [0.85], "ST_conf": [0.04]})
    assert railss.sobol_indices_plot(indices, ax=ax) is fig and ax.patches


def test_sobol_indices_plot_as_their_csv():
    indices = SobolIndices(pd.DataFrame({
        "parameter": ["gamma", "c_sy"], "S1": [0.8, 0.1], "S1_conf": [0.05, 0.02],
        "ST": [0.85, 0.12], "ST_conf": [0.04, 0.03]}), output="ride_index_30",
        conf_level=0.9, n_evaluations=64)
    frame = indices.to_pandas()
    assert not frame.attrs and len(indices) == 2
    assert set(frame["output"]) == {"ride_index_30"} and set(frame["conf_level"]) == {0.9}
    fig = indices.plot()
    assert isinstance(fig, Figure)
    assert fig.axes[0].get_title() == "Global sensitivity of the ride index 30"
    assert fig.axes[0].get_xlabel() and fig.axes[0].get_yticklabels()
    assert drawn(fig) == drawn(railss.sobol_indices_plot(_from_csv(frame)))
    # without the context column: the critical speed, the default output
    assert "critical speed" in railss.sobol_indices_plot(
        _from_csv(indices.table)).axes[0].get_title()


def test_the_scatters_x_tick_labels_are_short_and_apart():
    # stiffnesses and dampings of 1e5-1e6: no "100000150000200000", no offset (+1.1e6)
    rng = np.random.default_rng(0)
    table = pd.DataFrame({"c_sy": rng.uniform(1e5, 4e5, 50),
                          "k_px=k_py": rng.uniform(1.1e6, 1.3e6, 50),
                          "critical_speed": rng.uniform(50, 70, 50), "status": "critical"})
    fig = railss.critical_speed_scatter_plot(table, ["c_sy", "k_px=k_py"])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    panels = [ax for ax in fig.axes if ax.get_xlabel() in ("c_sy [N s/m]", "k_px=k_py [N/m]")]
    assert len(panels) == 2
    for ax in panels:
        lo, hi = ax.get_xlim()
        labels = [label for label, tick in zip(ax.get_xticklabels(), ax.get_xticks())
                  if label.get_text() and lo <= tick <= hi]
        assert 3 <= len(labels) <= 6
        boxes = [label.get_window_extent(renderer) for label in labels]
        gaps = [b.x0 - a.x1 for a, b in zip(boxes, boxes[1:])]
        assert min(gaps) > 20, [label.get_text() for label in labels]
        assert "+" not in ax.xaxis.get_offset_text().get_text()
        assert not ax.xaxis.get_major_formatter().get_useOffset()
