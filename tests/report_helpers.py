"""Shared by the report tests: a stand-in for the report's figure drawing, and the sections a
report wrote."""

import json

import matplotlib.pyplot

from railss import report_html

DRAW = report_html.save_figure  # the real drawing, for the one real report
#: What the quick stand-in writes for a figure: a PNG signature, an empty SVG.
PNG, SVG = b"\x89PNG\r\n\x1a\n canned", '<svg xmlns="http://www.w3.org/2000/svg"/>'


def quick_save(item, folder):
    """``save_figure`` without drawing (drawing is most of a report's time, and the one real
    report, in report_test.py, draws every figure): the figure's files stand in, the figure
    is closed."""
    (folder / f"{item.name}.png").write_bytes(PNG)
    (folder / f"{item.name}.svg").write_text(SVG)
    matplotlib.pyplot.close(item.figure)
    return PNG


def sections(folder):
    """The keys of the sections of the report in ``folder``, from its manifest."""
    return [s["key"] for s in json.loads((folder / "data" / "manifest.json").read_text())
            ["sections"]]
