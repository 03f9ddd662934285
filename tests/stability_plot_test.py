"""The stability plots draw the API's numbers, with units and labels, and no text on text."""

import io
import itertools
import subprocess
import sys
from pathlib import Path

import control
import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import railss
from railss import stability_plot as sp

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def locus():
    return railss.pole_locus("seed", np.linspace(5.0, 120.0, 116))


@pytest.fixture(scope="module")
def report_locus():
    """The report's locus: the study's speed grid (1-150 m/s)."""
    from railss.study import speed_grid
    return railss.pole_locus("seed", speed_grid())


@pytest.fixture(scope="module")
def sweep():
    return railss.critical_speed_sweep("seed", "gamma", np.linspace(0.02, 0.4, 6))


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def labels_of(fig):
    """Every axis label and title of a figure (secondary axes and colour bars included)."""
    texts = []
    for ax in fig.axes:
        texts += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()]
        for child in ax.child_axes:
            texts += [child.get_xlabel(), child.get_ylabel()]
    return [t for t in texts if t]


def assert_no_overlapping_text(fig):
    """Annotations, legends, titles and axis labels must not cover one another."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = []
    for ax in fig.axes:
        for artist in [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.texts]:
            if artist.get_text() and artist.get_visible():
                patch = getattr(artist, "get_bbox_patch", lambda: None)()
                box = (patch or artist).get_window_extent(renderer)
                boxes.append((artist.get_text()[:30], box))
        if ax.get_legend() is not None:
            boxes.append(("legend", ax.get_legend().get_window_extent(renderer)))
    for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2):
        assert not box_a.overlaps(box_b), f"text {a!r} overlaps {b!r}"


def from_csv(result, **options):
    """A result's to_pandas() written to CSV and read back, as the report's data files."""
    frame = pd.read_csv(io.StringIO(result.to_pandas().to_csv(index=False)), **options)
    assert not frame.attrs
    return frame


def line_data(fig):
    """The x and y data of every line of a figure, in drawing order."""
    return [(np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
            for ax in fig.axes for line in ax.lines]


def assert_same_lines(first, second):
    a, b = line_data(first), line_data(second)
    assert len(a) == len(b) and len(a) > 0
    for (xa, ya), (xb, yb) in zip(a, b):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ya, yb)


def assert_labelled(fig):
    """Both axes of the first axes labelled, with a unit in brackets."""
    ax = fig.axes[0]
    assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel(), (ax.get_xlabel(),
                                                                ax.get_ylabel())


def saved(fig, tmp_path, name):
    path = tmp_path / f"{name}.png"
    fig.savefig(path, dpi=80)
    assert path.stat().st_size > 10_000, f"{name}.png is suspiciously small"
    return path


def test_pole_locus_plot_marks_the_crossing(locus, tmp_path):
    fig = sp.pole_locus_plot(locus)
    assert isinstance(fig, Figure)
    texts = labels_of(fig)
    assert {"real part Re s [1/s]", "imaginary part Im s [rad/s]"} <= set(texts), texts
    notes = [t.get_text() for t in fig.axes[0].texts]
    crossing = locus.critical
    assert any(f"{crossing.speed:.1f} m/s ({crossing.speed * 3.6:.1f} km/h)" in n
               and crossing.mode in n for n in notes), notes
    # One line collection per branch, drawn from the locus's own poles, one colour per mode.
    collections = fig.axes[0].collections
    assert len(collections) == locus.poles.shape[1]
    segments = collections[0].get_segments()
    assert np.allclose(segments[0][0], [locus.poles[0, 0].real, locus.poles[0, 0].imag])
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(crossing.mode in t for t in legend)
    # No two branches in view look alike (a mode's colour, a shade and dashes for a repeat).
    shown = [c for c in collections if c.get_label() and not c.get_label().startswith("_")]
    looks = {(tuple(np.round(c.get_colors()[0], 4)), str(c.get_linestyle())) for c in shown}
    assert len(looks) == len(shown)
    # Every crossing of the locus's range is marked and numbered.
    others = [t for t in legend if "Re s > 0" in t]
    assert len(others) == len(crossing.crossings)
    assert any("67.6 m/s" in n for n in notes), notes
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "locus")
    by_speed = sp.pole_locus_plot(locus, color="speed")
    assert {"speed [m/s]", "speed [km/h]"} <= set(labels_of(by_speed))
    with pytest.raises(ValueError, match="color must be 'mode' or 'speed'"):
        sp.pole_locus_plot(locus, color="label")


def test_plots_draw_on_the_axes_given(locus, sweep):
    fig, axes = plt.subplots(2, 3, figsize=(18, 10))
    assert sp.pole_locus_plot(locus, ax=axes[0, 0]) is fig
    assert sp.critical_speed_sweep_plot(sweep, ax=axes[0, 1]) is fig
    assert sp.damping_plot(locus, ax=axes[:, 2]) is fig
    assert sp.pole_map_plot("seed", 61.0, ax=axes[1, 0]) is fig
    assert sp.critical_speed_plot(locus.critical, ax=axes[1, 1]) is fig
    assert axes[0, 1].lines and axes[1, 1].lines, "nothing drawn on the axes given"


def test_pole_map_plot_is_python_controls(tmp_path):
    fig = sp.pole_map_plot("seed", 61.0)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    (markers,) = [line for line in ax.lines if line.get_marker() == "x"]
    drawn = markers.get_xdata() + 1j * markers.get_ydata()
    assert np.allclose(np.sort_complex(drawn), np.sort_complex(railss.poles("seed", 61.0)))
    assert ax.get_xlabel() == "real part Re s [1/s]" and "61.0 m/s" in ax.get_title()
    notes = [t.get_text() for t in ax.texts]
    assert len(notes) == 3 and "bogie hunting, in phase" in notes[-1], notes
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "pole_map")


def test_pole_map_plot_of_the_modes_and_of_their_csv():
    table = railss.modes("seed", 61.0)
    fig = table.plot()
    assert isinstance(fig, Figure) and "seed: poles at 61.0 m/s" in fig.axes[0].get_title()
    assert_labelled(fig)
    assert_same_lines(fig, sp.pole_map_plot("seed", 61.0))
    assert_same_lines(fig, sp.pole_map_plot(from_csv(table)))
    with pytest.raises(TypeError, match="give the modes"):
        sp.pole_map_plot("seed")


def test_locus_as_python_control_root_locus(locus):
    cplt = control.pole_zero_plot(locus.to_pole_zero_data())
    assert len(cplt.lines[0, 2]) == locus.poles.shape[1], "one python-control line per branch"


def test_damping_plot(locus, tmp_path):
    fig = sp.damping_plot(locus)
    top, bottom = fig.axes[:2]
    assert top.get_ylabel() == "damping ratio [-]"
    assert bottom.get_ylabel() == "damped frequency [Hz]"
    assert bottom.get_xlabel() == "speed [m/s]" and "speed [km/h]" in labels_of(fig)
    legend = [t.get_text() for t in top.get_legend().get_texts()]
    assert any(locus.critical.mode in text for text in legend), legend
    # The curves are the locus's damping ratios.
    first = top.lines[0]
    branch = int(legend[0].split(":")[0].split()[-1])
    expected = np.where(locus.poles[:, branch].imag > 0, locus.damping_ratio[:, branch], np.nan)
    assert np.allclose(first.get_ydata(), expected, equal_nan=True)
    # The pole locus plot's colours and line styles, branch by branch.
    locus_fig = sp.pole_locus_plot(locus)
    drawn = {c.get_label(): (tuple(np.round(c.get_colors()[0][:3], 6)), c.get_linestyle())
             for c in locus_fig.axes[0].collections if c.get_label().startswith("branch ")}
    for line, text in zip(top.lines, [t for t in legend if t.startswith("branch ")]):
        if text in drawn:
            assert tuple(np.round(matplotlib.colors.to_rgb(line.get_color()), 6)) == \
                drawn[text][0], text
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "damping")


def test_critical_speed_sweep_plot(sweep, tmp_path):
    fig = sp.critical_speed_sweep_plot(sweep)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "effective conicity gamma [-]"
    assert ax.get_ylabel() == "critical speed [m/s]" and "critical speed [km/h]" in labels_of(fig)
    drawn = np.concatenate([line.get_ydata() for line in ax.lines[1:]])
    assert np.allclose(np.sort(drawn), np.sort(sweep["critical_speed"].dropna()))
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "sweep")
    assert_same_lines(fig, sweep.plot())
    back = sp.critical_speed_sweep_plot(from_csv(sweep))
    assert_same_lines(fig, back)
    assert labels_of(back) == labels_of(fig)


def test_stability_map_plot(sweep, tmp_path):
    smap = railss.stability_map("seed", np.linspace(10, 120, 30), "gamma",
                                np.linspace(0.02, 0.4, 20))
    fig = sp.stability_map_plot(smap, sweep=sweep)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "speed [m/s]" and ax.get_ylabel() == "effective conicity gamma [-]"
    assert "least damping ratio [-]" in labels_of(fig)
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "map")
    fig = sp.stability_map_plot(smap, quantity="max_real")
    assert "largest real part [1/s]" in labels_of(fig)
    with pytest.raises(ValueError, match="quantity must be one of"):
        sp.stability_map_plot(smap, quantity="damping")


def test_sensitivity_plot(tmp_path):
    table = railss.sensitivity("seed", ["gamma", "r0", "k_px", "m_c", "I_wz"])
    fig = sp.sensitivity_plot(table, top=4)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "change of the critical speed [%]"
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert len(ticks) == 4 and ticks[-1].startswith(table["parameter"][0]), ticks
    numbers = [t.get_text() for t in ax.texts]
    assert f"{table['sensitivity'][0]:+.3f}" in numbers
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "tornado")
    again, back = table.plot(top=4), sp.sensitivity_plot(from_csv(table), top=4)
    for other in (again, back):
        bars = [(p.get_x(), p.get_width()) for p in other.axes[0].patches]
        assert bars == [(p.get_x(), p.get_width()) for p in ax.patches] and bars
        assert labels_of(other) == labels_of(fig)


def test_critical_speed_plot_marks_every_crossing(tmp_path):
    result = railss.critical_speed("seed", v_max=150.0)
    crossings = result.crossings.to_pandas()
    fig = result.plot()
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "speed [m/s]" and "speed [km/h]" in labels_of(fig)
    assert ax.get_ylabel().endswith("[Hz]")
    marks = [line for line in ax.lines if line.get_gid() == "crossing"]
    assert [line.get_xdata()[0] for line in marks] == crossings["speed"].tolist()
    assert [line.get_ydata()[0] for line in marks] == crossings["frequency"].tolist()
    assert len(crossings) == 3
    notes = [t.get_text() for t in ax.texts]
    for row in crossings.itertuples():
        assert any(row.mode in n and f"{row.frequency:.2f} Hz" in n
                   and f"{row.speed:.1f} m/s" in n for n in notes), (row.speed, notes)
    assert [m.get_marker() for m in marks] == ["*", "^", "^"]
    # The intervals of instability, shaded from the result's own ends.
    spans = [p for p in ax.patches if p.get_width() > 0]
    drawn = [end for p in spans for end in (p.get_x(), p.get_x() + p.get_width())]
    assert drawn == pytest.approx([end for span in result.intervals for end in span])
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("critical speed 61.0 m/s (219.6 km/h)" in t for t in legend), legend
    assert any("unstable" in t for t in legend), legend
    assert_no_overlapping_text(fig)
    saved(fig, tmp_path, "critical_speed")
    # The crossings alone (the same marks, no shading), and from their CSV.
    alone = railss.hopf_crossings("seed", 1.0, 150.0).plot()
    back = sp.critical_speed_plot(from_csv(railss.hopf_crossings("seed", 1.0, 150.0)))
    assert_same_lines(alone, back)
    assert labels_of(alone) == labels_of(back)
    marks = [line for line in alone.axes[0].lines if line.get_gid() == "crossing"]
    assert [line.get_xdata()[0] for line in marks] == crossings["speed"].tolist()
    assert not [p for p in alone.axes[0].patches if p.get_width() > 0]
    with pytest.raises(ValueError, match="give a CriticalSpeed"):
        sp.critical_speed_plot(result.to_pandas())


def test_critical_speed_plot_of_a_stable_range_and_a_grid_search():
    stable = railss.critical_speed("seed", v_max=50.0).plot()
    assert "stable over the whole range" in stable.axes[0].get_title()
    assert "no pole crosses" in " ".join(t.get_text() for t in stable.axes[0].texts)
    grid = railss.critical_speed("seed", method="grid")
    fig = grid.plot()
    marks = [line for line in fig.axes[0].lines if line.get_gid() == "crossing"]
    assert len(marks) == len(grid.crossings) and "grid search" in fig.axes[0].get_title()


def test_critical_speed_amplitude_plot_of_the_result_and_of_its_csv():
    conicity = pd.DataFrame({"amplitude": [1e-3, 2e-3, 3e-3], "conicity": [0.05, 0.1, 0.2],
                             "wheel": "S1002", "rail": "60E1"})
    result = railss.critical_speed_amplitude("seed", conicity, v_max=150.0)
    fig = result.plot()
    assert isinstance(fig, Figure)
    assert fig.axes[0].get_title().startswith("seed: critical speed versus amplitude "
                                              "(S1002 / 60E1)")
    assert_labelled(fig)
    # A rail named 60E1 reads back as the number 600.0 unless told it is text.
    back = railss.critical_speed_amplitude_plot(from_csv(result, dtype={"rail": str}))
    assert_same_lines(fig, back)
    assert labels_of(back) == labels_of(fig)


@pytest.mark.slow
def test_root_locus_script(tmp_path):
    out = tmp_path / "locus.png"
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "root_locus_vs_speed.py"),
                           str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 10_000 and str(out) in done.stdout


def visible_branches(locus, ax):
    """The branches with a line (not a dot) inside the axes' limits, in the upper half-plane:
    a span of 1 % of the axes, 5 % for a real pole (it lies on the real axis's line)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    visible = []
    for b, branch in enumerate(locus.poles.T):
        inside = ((branch.real >= x0) & (branch.real <= x1) & (branch.imag >= max(y0, 0))
                  & (branch.imag <= y1))
        if not inside.any():
            continue
        span = max(np.ptp(branch.real[inside]) / (x1 - x0), np.ptp(branch.imag[inside]) / (y1 - y0))
        real = np.all(np.abs(branch.imag[inside]) / (y1 - y0) < 0.004)
        if span >= (0.05 if real else 0.01):
            visible.append(b)
    return visible


def test_locus_legend_lists_exactly_the_branches_in_view(report_locus):
    """Issue 16, item 15: on main the legend named 10 modes, 5 of them dots under the markers
    of the lowest speed or lines on the real axis."""
    fig = sp.pole_locus_plot(report_locus)
    ax = fig.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    modes = [t for t in legend if "Re s > 0" not in t and not t.startswith("poles at")]
    visible = visible_branches(report_locus, ax)
    assert {t.split(": ", 1)[-1] for t in modes} == {report_locus.labels[b] for b in visible}
    assert modes == [f"branch {b}: {report_locus.labels[b]}" for b in visible]
    # A branch that lies on another one all along is drawn wider, beneath it.
    from matplotlib.collections import LineCollection
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    scale = np.array([ax.get_xlim()[1] - ax.get_xlim()[0], ax.get_ylim()[1] - ax.get_ylim()[0]])
    for a, b in itertools.permutations(visible, 2):
        pa = np.column_stack([report_locus.poles[:, a].real, report_locus.poles[:, a].imag])
        pb = np.column_stack([report_locus.poles[:, b].real, report_locus.poles[:, b].imag])
        gap = np.abs((pa - pb) / scale).max()
        if gap < 0.002 and a < b:
            assert lines[a].get_linewidth()[0] > 2 * lines[b].get_linewidth()[0], (a, b)
            assert lines[a].get_zorder() < lines[b].get_zorder()


def test_locus_marks_every_crossing_visibly(report_locus):
    """Issue 16, item 15: on main the 67.6 m/s crossing's triangle lay under the critical
    speed's star, and the two triangles differed only in the legend's text."""
    fig = sp.pole_locus_plot(report_locus)
    ax = fig.axes[0]
    fig.canvas.draw()
    crossings = report_locus.critical.crossings.to_pandas()
    crossings = crossings[crossings.frequency > 0]
    boxes = []
    for row in crossings.itertuples():
        omega = 2 * np.pi * row.frequency
        (marker,) = [line for line in ax.lines if len(line.get_xdata()) == 1
                     and line.get_xdata()[0] == 0.0 and np.isclose(line.get_ydata()[0], omega)]
        assert marker.get_visible() and marker.get_markersize() >= 5
        x, y = ax.transData.transform((0.0, omega))
        half = marker.get_markersize() * fig.dpi / 72 / 2
        boxes.append((row.speed, (x - half, y - half, x + half, y + half)))
        notes = [t for t in ax.texts if f"{row.speed:.1f} m/s" in t.get_text()
                 and f"{row.frequency:.2f} Hz" in t.get_text()]
        assert len(notes) == 1, f"the crossing at {row.speed:.1f} m/s has no note of its own"
    for (va, a), (vb, b) in itertools.combinations(boxes, 2):
        apart = a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
        assert apart, f"the markers of {va:.1f} and {vb:.1f} m/s cover each other"
    assert_no_overlapping_text(fig)


def test_stability_map_has_round_ticks_and_a_legend_off_the_map(sweep):
    """Issue 16, item 19: on main the colour bar's ticks were odd fractions of the data's
    range (0.0791, -0.1077) and the legend covered the map's top right corner."""
    smap = railss.stability_map("seed", np.linspace(1.0, 150.0, 25), "gamma",
                                np.linspace(0.02, 0.4, 12))
    for quantity in ("min_damping", "max_real"):
        fig = sp.stability_map_plot(smap, quantity=quantity, sweep=sweep)
        ax, bar = fig.axes[0], fig.axes[1]
        ticks = [t for t in bar.get_yticks() if bar.get_ylim()[0] <= t <= bar.get_ylim()[1]]
        assert len(ticks) >= 4, ticks
        for tick in ticks:  # one or two significant digits: 0.08, -0.25, 2.5, 0.0
            assert tick == 0 or np.isclose(tick, float(f"{tick:.2g}"), rtol=1e-9, atol=0), ticks
        assert 0.0 in np.round(ticks, 12)
        data = getattr(smap, quantity)
        assert bar.get_ylim()[0] <= data.min() and bar.get_ylim()[1] >= data.max()
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        legend = ax.get_legend().get_window_extent(renderer)
        assert not legend.overlaps(ax.get_window_extent(renderer)), "the legend covers the map"
        assert_no_overlapping_text(fig)


def test_damping_plot_tells_every_branch_apart(report_locus):
    """Issue 16, item 16: on main four hunting branches were drawn in two colours, and the
    bogie yaw branch in phase lay hidden under the one out of phase."""
    fig = sp.damping_plot(report_locus)
    top = fig.axes[0]
    lines = [line for line in top.lines if line.get_label().startswith("branch ")]
    looks = [(matplotlib.colors.to_hex(line.get_color()), line.get_linestyle())
             for line in lines]
    assert len(set(looks)) == len(looks), "two branches drawn alike"
    hunting = [line for line in lines if "hunting" in line.get_label()]
    assert len(hunting) >= 4
    assert len({matplotlib.colors.to_hex(line.get_color()) for line in hunting}) == len(hunting)
    # Two branches on top of each other all along: the one beneath is wider.
    low, high = top.get_ylim()
    for a, b in itertools.combinations(lines, 2):
        if np.nanmax(np.abs(a.get_ydata() - b.get_ydata())) < 0.002 * (high - low):
            below, above = sorted((a, b), key=lambda line: line.get_zorder())
            assert below.get_linewidth() > 2 * above.get_linewidth(), (a.get_label(),
                                                                        b.get_label())
            break
    else:
        raise AssertionError("the seed's two bogie yaw branches should coincide")
