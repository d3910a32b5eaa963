"""The cheap drawing paths of ``ambctl.plots`` draw what matplotlib's own would.

Sources: matplotlib's ``LogLocator`` (base 10, minor ticks at 2..9 × 10^k, the default
of a log axis; a log axis spanning less than a decade labels its minor ticks) and its
own title placement (``Axes._update_title_position``: the title is moved up only when
the y axis's offset text would meet it). Positions are compared in pixels of one
rendering, to 1e-6 px: both paths run the same transforms on the same numbers.
"""

from __future__ import annotations

import io

import numpy as np
import pytest

mpl = pytest.importorskip("matplotlib")
from matplotlib.ticker import NullLocator  # noqa: E402

from ambctl import plots  # noqa: E402


def _log_figure(lo: float, hi: float):
    fig, ax = plots._figure((6, 4))
    f = np.logspace(np.log10(lo), np.log10(hi), 50)
    ax.loglog(f, 1 / f)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_xlim(lo, hi)
    return fig, ax


def _segments_x(ax):
    """x data positions of the minor grid lines this module added."""
    cols = [c for c in ax.collections if c.get_transform() is not None
            and len(c.get_segments()) and c.get_offsets().size <= 2]
    xs = set()
    for c in cols:
        for seg in c.get_segments():
            if seg[0][1] == 0.0 and seg[1][1] == 1.0:        # x-axis grid line
                xs.add(round(float(seg[0][0]), 9))
    return xs


def test_minor_ticks_become_lines_at_matplotlibs_positions():
    fig, ax = _log_figure(1.0, 1e4)
    expected = np.asarray(ax.xaxis.get_minorticklocs())
    lo, hi = ax.get_xlim()
    expected = expected[(expected >= lo) & (expected <= hi)]
    # LogLocator's minor ticks on [1, 1e4]: m·10^k, m = 2..9, k = 0..3 (32 of them)
    assert sorted(np.round(expected, 9)) == sorted(
        round(m * 10.0 ** k, 9) for k in range(4) for m in range(2, 10))
    plots._minor_ticks_as_lines(fig)
    assert isinstance(ax.xaxis.get_minor_locator(), NullLocator)
    assert _segments_x(ax) == {round(float(x), 9) for x in expected}
    # one mark per minor tick (the marks collection's offsets), drawn outside the axes
    marks = [c for c in ax.collections if c.get_offsets().shape[0] == len(expected)]
    assert marks and not marks[0].get_clip_on()
    assert plots._png(fig)[:4] == b"\x89PNG"


def test_labelled_minor_ticks_are_left_to_matplotlib():
    # 2 to 8 spans less than a decade: LogFormatter labels the minor ticks (3, 4, 6 ...)
    fig, ax = _log_figure(2.0, 8.0)
    locator = ax.xaxis.get_minor_locator()
    plots._minor_ticks_as_lines(fig)
    assert ax.xaxis.get_minor_locator() is locator
    assert not _segments_x(ax)


def _title_extent(y_values, fixed: bool):
    fig, ax = plots._figure((5, 3.5))
    ax.plot(np.arange(len(y_values)), y_values)
    ax.set_title("a title long enough to reach the offset text at the top left corner")
    if fixed:
        plots._fixed_titles(fig)
    fig.savefig(io.BytesIO(), format="png", dpi=plots.DPI)
    return np.asarray(ax.title.get_window_extent().extents)


@pytest.mark.parametrize("y", [np.array([0.0, 1.0, 0.5]),                # no offset text
                               1e5 + np.array([0.0, 1e-3, 5e-4])])       # offset text
def test_titles_where_matplotlib_puts_them(y):
    ours = _title_extent(y, fixed=True)
    theirs = _title_extent(y, fixed=False)
    assert np.allclose(ours, theirs, atol=1e-6, rtol=0)


def test_title_pass_skipped_only_without_offset_text():
    fig, (a, b) = plots._figure((5, 6), 2, 1)
    a.plot([0, 1], [0, 1])
    b.plot([0, 1], 1e5 + np.array([0.0, 1e-3]))
    a.set_title("plain")
    b.set_title("offset")
    plots._fixed_titles(fig)
    assert a._autotitlepos is False
    assert b._autotitlepos is not False           # matplotlib still places this one
