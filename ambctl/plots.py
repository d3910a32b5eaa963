"""Plots (matplotlib only here): responses like Houlston et al. figures 3 and 4.

Every figure is a ``matplotlib.figure.Figure`` with its own Agg canvas
(``FigureCanvasAgg``): no pyplot, no global figure manager or state, so drawing is
thread-safe and nothing is left open. Plots draw only: every number they draw (responses, frequency responses, singular
values) and every axis label with its unit comes from ``report.py``'s plot data
(``response_plot_data``, ``reduction_plot_data``, ``design_plot_data``) or from the
modes of a ``RunResult``. ``tests/test_units.py`` checks that this module calls no
numerical library.
"""

from __future__ import annotations

import io

import matplotlib as mpl
import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullLocator

from .pipeline import RunResult

#: resolution of every PNG [dots per inch]; the figure is laid out at it, so the text
#: extents measured for the layout are the ones drawn
DPI = 110


def _figure(figsize, nrows: int = 1, ncols: int = 1, **subplots):
    """A new figure on its own Agg canvas and its axes (``Figure.subplots``)."""
    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **subplots)


def _margins(fig, *, left: float = 0.95, right: float = 0.25, bottom: float = 0.6,
             top: float = 0.45, hspace: float = 0.12, wspace: float | None = None) -> None:
    """A fixed layout: the margins in inches (``hspace`` as a fraction of the axes
    height), for figures whose labels are known to fit. ``tight_layout`` measures every
    text first, about a third of a figure's time; it stays where the content varies (a
    legend outside the axes, a note of unknown length, titles between panels)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h,
                        top=1 - top / h, hspace=hspace, wspace=wspace)


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _power_of_ten(value, pos=None) -> str:
    """A log axis's tick label as plain text, 10³ or 2×10⁻⁴ (the default labels are
    mathtext, whose parser is a sizeable part of a figure's first drawing)."""
    if value == 0:
        return "0"
    mantissa, exponent = f"{value:.0e}".split("e")
    sign = "−" if mantissa.startswith("-") else ""
    mantissa = mantissa.lstrip("-")
    power = "10" + str(int(exponent)).translate(_SUPERSCRIPT)
    return sign + (power if mantissa == "1" else f"{mantissa}×{power}")


def _plain_log_labels(fig) -> None:
    """Plain-text major labels on every log axis (``_power_of_ten``)."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() in ("log", "symlog") and not isinstance(
                    axis.get_major_formatter(), FuncFormatter):
                axis.set_major_formatter(FuncFormatter(_power_of_ten))


def _minor_ticks_as_lines(fig) -> None:
    """Draw each unlabelled minor tick and its grid line as one line collection per axis.

    matplotlib makes a ``Tick`` object (two marks, two labels, a grid line) for every
    minor tick of a log axis, and building and laying out these objects was about a
    third of a figure's time. When the minor formatter labels none of them (the usual
    case; a log axis spanning less than a decade labels its minor ticks, and is left to
    matplotlib), the same marks and grid lines, in the same style, are drawn as two
    ``LineCollection`` objects instead and the axis's minor locator is set to none. Call
    it once the axes' limits are final."""
    plan = []
    for ax in fig.axes:
        for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y")):
            if isinstance(axis.get_minor_locator(), NullLocator):
                continue
            lo, hi = sorted(axis.get_view_interval())
            locs = np.asarray(axis.get_minorticklocs(), dtype=float)
            locs = locs[(locs >= lo - 1e-9 * abs(hi - lo)) & (locs <= hi + 1e-9 * abs(hi - lo))]
            labels = axis.get_minor_formatter().format_ticks(list(locs)) if len(locs) else []
            if any(labels):
                continue
            plan.append((ax, axis, name, locs))
    for ax, axis, name, locs in plan:          # every locator read before any is changed
        sample = axis.get_minor_ticks(1)[0]    # the style matplotlib would draw them in
        axis.set_minor_locator(NullLocator())
        if not len(locs):
            continue
        grid, mark = sample.gridline, sample.tick1line
        xy = np.zeros((len(locs), 2))
        xy[:, 0 if name == "x" else 1] = locs
        blended = ax.get_xaxis_transform() if name == "x" else ax.get_yaxis_transform()
        if grid.get_visible():
            ends = np.array([[0.0, 1.0]] * len(locs))
            segs = (np.stack([np.column_stack([locs, ends[:, 0]]),
                              np.column_stack([locs, ends[:, 1]])], axis=1)
                    if name == "x" else
                    np.stack([np.column_stack([ends[:, 0], locs]),
                              np.column_stack([ends[:, 1], locs])], axis=1))
            ax.add_collection(mpl.collections.LineCollection(
                segs, transform=blended, colors=[grid.get_color()],
                linewidths=grid.get_linewidth(), linestyles=grid.get_linestyle(),
                alpha=grid.get_alpha(), zorder=grid.get_zorder()), autolim=False)
        if mark.get_visible() and mark.get_markersize() > 0:
            size = mark.get_markersize() * fig.dpi / 72       # [pixels]
            inward = mpl.rcParams[f"{name}tick.direction"] == "in"
            end = size if inward else -size
            seg = [[(0, 0), (0, end)]] if name == "x" else [[(0, 0), (end, 0)]]
            marks = mpl.collections.LineCollection(
                seg, offsets=xy, offset_transform=blended, transform=mpl.transforms.IdentityTransform(),
                colors=[mark.get_color()], linewidths=mark.get_markeredgewidth(),
                zorder=2.5, clip_on=False)
            ax.add_collection(marks, autolim=False)


def _fixed_titles(fig) -> None:
    """Axes titles at their default place without matplotlib's measuring pass.

    Before drawing a titled axes, matplotlib measures its y axis's tick labels only to
    see whether the axis's offset text ('1e-5' above the axis) would meet the title, and
    moves the title up if so; that pass was about a fifth of a figure's time. Where the
    y axis has no offset text (and the x axis has no ticks or label at the top), the
    title stays where matplotlib puts it, and the pass is skipped; otherwise it runs."""
    for ax in fig.axes:
        if not ax.get_title() or ax.xaxis.get_ticks_position() != "bottom" or \
                ax.xaxis.get_label_position() != "bottom":
            continue
        fmt = ax.yaxis.get_major_formatter()
        fmt.set_locs(ax.yaxis.get_majorticklocs())
        if not fmt.get_offset() and hasattr(ax, "_autotitlepos"):
            ax._autotitlepos = False           # matplotlib's own flag for a placed title


def _png(fig) -> bytes:
    _plain_log_labels(fig)
    _minor_ticks_as_lines(fig)
    _fixed_titles(fig)
    buf = io.BytesIO()
    # zlib level 1: about 20 % larger files than the default 6, drawn the same, and
    # the encoding no longer a tenth of a figure's time
    fig.savefig(buf, format="png", dpi=DPI, pil_kwargs={"compress_level": 1})
    return buf.getvalue()


def _tight_layout(fig, **kwargs) -> None:
    """``Figure.tight_layout`` with the cheap labels and minor ticks already in place (it
    measures every text, so they must be the ones drawn)."""
    _plain_log_labels(fig)
    _minor_ticks_as_lines(fig)
    fig.tight_layout(**kwargs)


def _label_axes(axes, data: dict) -> None:
    axes[0].set_ylabel(data["state_label"])
    axes[1].set_ylabel(data["input_label"])
    axes[2].set_ylabel(data["rate_label"])
    axes[2].set_xlabel(data["time_label"])


def response_figure(data: dict, kind: str):
    """States, plant inputs and their rates of one closed-loop response (three panels),
    from ``report.response_plot_data``."""
    r = data["responses"][kind]
    fig, axes = _figure((7, 7.5), 3, 1, sharex=True)
    for row, name in zip(r["x"], data["states"]):
        axes[0].plot(r["t"], row, label=name)
    for row, rate, name, rate_name in zip(r["u"], r["v"], data["inputs"], data["rates"]):
        axes[1].plot(r["t"], row, label=name)
        axes[2].plot(r["t"], rate, label=rate_name)
    _label_axes(axes, data)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small", ncol=3)
    axes[0].set_title(f"{kind}: response to the initial state, J = {r['J']:.6g}")
    _margins(fig)
    return fig


def comparison_figure(data: dict):
    """Every simulated controller on one figure: states, plant inputs and their rates,
    from ``report.response_plot_data``."""
    fig, axes = _figure((7, 7.5), 3, 1, sharex=True)
    styles = ["-", "--", ":", "-."]
    for i, (kind, r) in enumerate(data["responses"].items()):
        ls = styles[i % len(styles)]
        for j, (row, name) in enumerate(zip(r["x"], data["states"])):
            axes[0].plot(r["t"], row, ls, color=f"C{j}", label=f"{kind} {name}")
        for j, (row, rate, name, rate_name) in enumerate(zip(r["u"], r["v"], data["inputs"],
                                                             data["rates"])):
            axes[1].plot(r["t"], row, ls, color=f"C{j}", label=f"{kind} {name}")
            axes[2].plot(r["t"], rate, ls, color=f"C{j}", label=f"{kind} {rate_name}")
    _label_axes(axes, data)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    axes[0].set_title(" vs ".join(data["responses"]))
    _margins(fig)
    return fig


def response_plots(data: dict) -> dict[str, bytes]:
    """PNG files: ``response_<type>.png`` for each controller and ``compare.png``.

    ``data`` is ``report.response_plot_data(result)`` (empty: no files)."""
    if not data:
        return {}
    files = {f"response_{kind}.png": _png(response_figure(data, kind))
             for kind in data["responses"]}
    if len(data["responses"]) > 1:
        files["compare.png"] = _png(comparison_figure(data))
    return files


_WHIRL_STYLE = {"forward": ("^", "C3"), "backward": ("v", "C0"), "planar": ("o", "C7")}


def _real_roots_note(result: RunResult) -> str:
    """The real roots at each speed, for a note: 'rpm: +398.7 (x2), -398.7 (x2) 1/s'."""
    lines = []
    for ms in result.modes:
        values: dict[str, int] = {}
        for r in ms.real_roots:
            key = f"{r.value:+.4g}"
            values[key] = values.get(key, 0) + 1
        if values:
            lines.append(f"{ms.speed_rpm:g} rpm: " + ", ".join(
                k + (f" (×{n})" if n > 1 else "") for k, n in values.items()))
    return ("real (non-oscillating) roots [1/s], not plotted:\n" + "\n".join(lines)
            if lines else "")


def campbell_figure(result: RunResult):
    """Campbell diagram: damped natural frequencies of the oscillating modes against speed,
    whirl marked, each mode's line along its track (by shape), 1x line; the real roots in
    a note."""
    fig, ax = _figure((7, 5))
    rpm = [ms.speed_rpm for ms in result.modes]
    points: dict[str, tuple[list, list]] = {}          # one line of markers per whirl
    for speed, ms in zip(rpm, result.modes):
        for m in ms.modes:
            xs, ys = points.setdefault(m.whirl, ([], []))
            xs.append(speed)
            ys.append(m.frequency_hz)
    for whirl, (xs, ys) in points.items():
        marker, color = _WHIRL_STYLE[whirl]
        ax.plot(xs, ys, marker, color=color, ls="none", label=whirl)
    # each mode's line follows its track (tracked by shape, model.modes.campbell_tracks)
    lines: dict = {}
    for speed, ms in sorted(zip(rpm, result.modes), key=lambda p: p[0]):
        for m in ms.modes:
            if m.track is not None:
                lines.setdefault(m.track, []).append((speed, m.frequency_hz))
    for points in lines.values():
        if len(points) > 1:
            ax.plot([p[0] for p in points], [p[1] for p in points], "-", color="0.75",
                    lw=0.8, zorder=0)
    if rpm and max(rpm) > 0:
        ax.plot([0, max(rpm)], [0, max(rpm) / 60], "k--", lw=1, label="1x (synchronous)")
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("damped natural frequency [Hz]")
    ax.set_title("Campbell diagram (oscillating modes)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    note = _real_roots_note(result)
    if note:                                   # under the axes, where it hides no mode
        rows = note.count("\n") + 1
        fig.set_figheight(5 + 0.16 * rows)
        fig.text(0.02, 0.01, note, va="bottom", ha="left", fontsize="x-small")
        _margins(fig, bottom=0.6 + 0.16 * rows + 0.05, top=0.4)
    else:
        _margins(fig, top=0.4)
    return fig


def _shaft_marks(ax, rotor_cfg) -> list:
    """Bearings, sensors, discs and masses marked on the shaft axis (y = 0)."""
    handles = []
    groups = (("bearing", [b.at for b in rotor_cfg.bearings], "s", "C1", 7),
              ("sensor", [x.at for x in rotor_cfg.sensors], "^", "C2", 6),
              ("disc", [d.at for d in rotor_cfg.discs] + [m.at for m in rotor_cfg.masses],
               "D", "C4", 5),
              ("support", [x.at for x in rotor_cfg.supports], "|", "k", 10))
    for label, at, marker, color, size in groups:
        if at:
            (h,) = ax.plot(at, [0.0] * len(at), marker, color=color, ms=size, ls="none",
                           mfc="none" if marker != "|" else color, label=label, zorder=3)
            handles.append(h)
    return handles


def mode_shapes_figure(data: dict):
    """The lowest oscillating mode shapes at standstill (else the first analysis speed):
    x and y displacement along the shaft, bearings, sensors and discs marked; from
    ``report.mode_shape_plot_data``."""
    shown = data["modes"]
    rows = max(len(shown), 1)
    fig, axes = _figure((7, 1.6 * rows + 0.8), rows, 1, sharex=True,
                             squeeze=False)
    for k, (ax, m) in enumerate(zip(axes[:, 0], shown)):
        for d, style in (("x", "-"), ("y", "--")):
            if d in m["lines"]:
                z, shape = m["lines"][d]
                ax.plot(z, shape, style, marker=".", ms=3, label=d)
        ax.axhline(0, color="0.7", lw=0.5)
        if data["rotor_config"] is not None:
            _shaft_marks(ax, data["rotor_config"])
        ax.set_title(m["title"], fontsize="small")
        if k == 0:
            ax.legend(fontsize="x-small", loc="upper right", ncol=3)
    if not shown:
        axes[0, 0].text(0.5, 0.5, "no oscillating modes computed", ha="center",
                        transform=axes[0, 0].transAxes)
    axes[-1, 0].set_xlabel(data["position_label"])
    fig.suptitle(f"mode shapes at {data['speed_rpm']:g} rpm", fontsize="small")
    # one y label for every panel (it is longer than a panel is high)
    fig.supylabel(data["shape_label"], x=0.1 / fig.get_size_inches()[0], ha="left")
    _margins(fig, top=0.6, bottom=0.5, hspace=0.32)     # a title above every panel
    return fig


def reduction_figure(data: dict):
    """Largest singular value of the input-to-sensor response, full against reduced,
    from ``report.reduction_plot_data``."""
    fig, ax = _figure((7, 4.5))
    for key, style in (("full", "-"), ("reduced", "--")):
        ax.loglog(data["f"], data[key]["sigma"], style, label=data[key]["label"])
    ax.set_xlabel(data["frequency_label"])
    ax.set_ylabel(data["sigma_label"])
    err = data["error_percent"]
    ax.set_title(f"reduction error up to {data['up_to_hz']:g} Hz: "
                 + (f"{err:.3g} %" if err is not None else "n/a"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    _margins(fig)
    return fig


def model_plots(result: RunResult, data: dict) -> dict[str, bytes]:
    """PNG files of the model stages: Campbell diagram, mode shapes, reduction.

    ``data`` is ``report.model_plot_data(result, what)``: ``campbell`` (draw
    ``result.modes``), ``mode_shapes`` and ``reduction`` (each empty or absent when there
    is nothing to draw)."""
    files = {}
    if data.get("campbell") and result.modes:
        files["campbell.png"] = _png(campbell_figure(result))
    if data.get("mode_shapes"):
        files["mode_shapes.png"] = _png(mode_shapes_figure(data["mode_shapes"]))
    if data.get("reduction"):
        files["reduction.png"] = _png(reduction_figure(data["reduction"]))
    return files


def controller_bode_figure(data: dict):
    """Bode plot of each output-feedback controller, channel by channel (Sivrioglu figs. 6
    and 8), from ``report.design_plot_data``."""
    fig, (ax_m, ax_p) = _figure((7, 6), 2, 1, sharex=True)
    for i, (kind, b) in enumerate(data["bode"].items()):
        f, mag, phase = b["f"], b["magnitude"], b["phase_deg"]
        ls = ["-", "--", ":"][i % 3]
        for a, out in enumerate(b["outputs"]):
            for c, inp in enumerate(b["inputs"]):
                ax_m.loglog(f, mag[:, a, c], ls, label=f"{kind} {out} <- {inp}")
                ax_p.semilogx(f, phase[:, a, c], ls)
    ax_m.set_ylabel(data["bode_label"])
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="x-small", ncol=2)
    ax_m.set_title("controllers")
    _margins(fig)
    return fig


def sigma_figure(data: dict):
    """Largest singular value of the closed loop T_zw against each design's bound γ."""
    fig, ax = _figure((7, 4.5))
    for i, (kind, d) in enumerate(data["sigma"].items()):
        ax.semilogx(d["f"], d["sigma"], color=f"C{i}", label=f"{kind}: σ̄(T_zw)")
        ax.axhline(d["bound"], color=f"C{i}", ls="--", lw=1,
                   label=f"{kind}: bound γ = {d['bound']:.4g}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("σ̄(T_zw) [-] (weighted signals)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    _margins(fig, top=0.2)
    return fig


def impulse_figure(data: dict):
    """Sensor response to a unit impulse of coil current at the first input, each design
    closed around the full model when there is one (Sivrioglu figs. 7 and 11); the
    responses are ``simulate.ImpulseResponse`` objects from ``report.design_plot_data``."""
    responses = data["impulse"]
    fig, axes = _figure((5 * len(responses), 4), 1, len(responses),
                             squeeze=False, sharey=True)
    for ax, (kind, r) in zip(axes[0], responses.items()):
        for j, name in enumerate(r.outputs):
            ax.plot(r.t * 1e3, r.y[j], label=name)
        ax.set_title(f"{kind}: impulse at {r.input}")
        ax.set_xlabel("time [ms]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[0][0].set_ylabel(data["impulse_label"])
    _margins(fig, top=0.4, wspace=0.08)
    return fig


def design_plots(data: dict) -> dict[str, bytes]:
    """PNG files of output-feedback designs: controller Bode, σ(T_zw), impulse response.

    ``data`` is ``report.design_plot_data(result)`` (empty: no files)."""
    if not data:
        return {}
    files = {"controller_bode.png": _png(controller_bode_figure(data))}
    if data["sigma"]:                   # designs on a generalised plant only
        files["sigma_tzw.png"] = _png(sigma_figure(data))
    files["impulse.png"] = _png(impulse_figure(data))
    return files


def scenario_figure(name: str, d: dict):
    """One scenario, every controller: sensor displacements [µm] against the backup
    clearance, currents [A] against the amplifier's limit, bearing force rates [N/s] and
    voltage demands [V] against the bus voltage; from
    ``report_scenarios.scenario_plot_data``."""
    fig, axes = _figure((7.5, 9.5), 4, 1, sharex=True)
    styles = ["-", "--", ":", "-."]
    for i, (kind, r) in enumerate(d["runs"].items()):
        ls = styles[i % len(styles)]
        for j, (row, sensor) in enumerate(zip(r["sensors"], d["sensor_names"])):
            axes[0].plot(r["t"], row, ls, color=f"C{j}", label=f"{kind} {sensor}")
        for j, (row, inp) in enumerate(zip(r["current"], r["inputs"])):
            axes[1].plot(r["t"], row, ls, color=f"C{j}", label=f"{kind} {inp}")
        for j, (row, brg) in enumerate(zip(r["force_rate"], d["bearing_names"])):
            axes[2].plot(r["t"], row, ls, color=f"C{j}", label=f"{kind} {brg}")
        if r["voltage"] is not None:
            for j, (row, inp) in enumerate(zip(r["voltage"], r["voltage_inputs"])):
                axes[3].plot(r["t"], row, ls, color=f"C{j}", label=f"{kind} {inp}")
    for ax, limit, what in ((axes[0], d["clearance_um"], "backup clearance"),
                            (axes[1], d["current_limit_a"], "current limit"),
                            (axes[3], d["voltage_limit_v"], "bus voltage")):
        if limit is not None:
            ax.axhline(limit, color="k", lw=0.8, ls="--", label=what)
            if ax is not axes[3]:
                ax.axhline(-limit, color="k", lw=0.8, ls="--")
    axes[0].set_ylabel("displacement at the sensors [µm]")
    axes[1].set_ylabel("control current [A]")
    axes[2].set_ylabel("bearing force rate [N/s]")
    axes[3].set_ylabel("voltage demand [V]")
    axes[3].set_xlabel("time [ms]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    axes[0].set_title(d["title"], fontsize="small")
    _margins(fig, top=0.55, hspace=0.1)
    return fig


def orbit_figure(name: str, d: dict):
    """The shaft centre's orbit at each sensor station (x against y [µm]) of a 4-DOF
    rotor, every controller; from ``report_scenarios.scenario_plot_data``."""
    stations = max(len(r["orbit"]) for r in d["runs"].values())
    fig, axes = _figure((4.5 * stations, 4.5), 1, stations, squeeze=False)
    for i, (kind, r) in enumerate(d["runs"].items()):
        for ax, (x, y, station) in zip(axes[0], r["orbit"]):
            ax.plot(x, y, color=f"C{i}", lw=0.8, label=kind)
            ax.set_title(f"sensor {station}", fontsize="small")
    for ax in axes[0]:
        ax.set_xlabel("x [µm]")
        ax.set_ylabel("y [µm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    fig.suptitle(d["title"], fontsize="small")
    _tight_layout(fig)
    return fig


def scenario_plots(data: dict) -> dict[str, bytes]:
    """PNG files: ``scenario_<name>.png`` for each scenario, and ``orbit_<name>.png``
    for a 4-DOF rotor; ``data`` is ``report_scenarios.scenario_plot_data(result)``."""
    files = {}
    for name, d in data.items():
        if not d["runs"]:
            continue
        files[f"scenario_{d['file_name']}.png"] = _png(scenario_figure(name, d))
        if any(r["orbit"] for r in d["runs"].values()):
            files[f"orbit_{d['file_name']}.png"] = _png(orbit_figure(name, d))
    return files


def sensitivity_figure(d: dict):
    """|S_ii| of every axis [dB] against frequency with the ISO 14839-3 zone limits as
    horizontal lines and the zones labelled (the ISO picture), from
    ``signoff.sensitivity.plot_data``."""
    fig, ax = _figure((7.5, 4.8))
    for i, a in enumerate(d["axes"]):
        ax.semilogx(d["f"], a["db"], color=f"C{i}", lw=1.2,
                    label=f"{a['name']}: peak {a['peak_db']:.1f} dB at "
                          f"{a['peak_hz']:.4g} Hz, zone {a['zone']}")
        ax.plot([a["peak_hz"]], [a["peak_db"]], "o", color=f"C{i}", ms=4)
    limits, (bottom, top) = d["limits_db"], d["y_range_db"]
    edges = [bottom] + limits + [top]
    for value, ratio in zip(limits, d["limits"]):
        ax.axhline(value, color="k", lw=0.8, ls="--")
        ax.text(d["f"][0], value, f" {ratio:g} ({value:.1f} dB)", va="bottom",
                ha="left", fontsize="x-small")
    for zone, lo, hi in zip(d["zones"], edges[:-1], edges[1:]):
        ax.text(1.01, (lo + hi) / 2, zone, transform=ax.get_yaxis_transform(),
                ha="left", va="center", fontsize="medium", fontweight="bold")
    if d["nyquist_hz"] is not None:
        ax.axvline(d["nyquist_hz"], color="0.5", lw=0.8, ls=":")
        ax.text(d["nyquist_hz"], top, "Nyquist ", rotation=90, ha="right",
                va="top", fontsize="x-small", color="0.4")
    ax.set_ylim(bottom, top)
    ax.set_xlim(d["f"][0], d["f"][-1])
    ax.set_xlabel(d["frequency_label"])
    ax.set_ylabel(d["magnitude_label"])
    ax.set_title(f"{d['title']}\n{d['standard']}", fontsize="small")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", loc="lower right")
    _margins(fig, right=0.4, top=0.6)
    return fig


def sensitivity_sigma_figure(d: dict):
    """σ̄(S) and σ̄(T) [dB] and σ̄(KS) [its unit] against frequency, from
    ``signoff.sensitivity.plot_data``."""
    rows = 2 if d["sigma_KS"] is not None else 1
    fig, axes = _figure((7.5, 3.2 * rows + 0.6), rows, 1, sharex=True,
                             squeeze=False)
    ax = axes[0, 0]
    ax.semilogx(d["f"], d["sigma_S_db"], label="σ̄(S)")
    ax.semilogx(d["f"], d["sigma_T_db"], "--", label="σ̄(T)")
    ax.set_ylabel(d["sigma_label"])
    ax.set_title(d["title"], fontsize="small")
    if rows == 2:
        axes[1, 0].loglog(d["f"], d["sigma_KS"], color="C2", label="σ̄(KS)")
        axes[1, 0].set_ylabel(d["KS_label"])
    for a in axes[:, 0]:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize="small")
        if d["nyquist_hz"] is not None:
            a.axvline(d["nyquist_hz"], color="0.5", lw=0.8, ls=":")
    axes[-1, 0].set_xlabel(d["frequency_label"])
    axes[-1, 0].set_xlim(d["f"][0], d["f"][-1])
    _margins(fig)
    return fig


def sampled_controller_bode_figure(d: dict):
    """The discrete controller with its delay beside the continuous one, channel by
    channel, up to Nyquist, from ``signoff.sensitivity.plot_data``'s ``bode``."""
    b = d["bode"]
    fig, (ax_m, ax_p) = _figure((7.5, 6), 2, 1, sharex=True)
    for i, name in enumerate(b["channels"]):
        ax_m.semilogx(b["f"], b["continuous_db"][i], color=f"C{i}", lw=1,
                      label=f"{name} continuous")
        ax_m.semilogx(b["f"], b["discrete_db"][i], "--", color=f"C{i}", lw=1.2,
                      label=f"{name} discrete, delayed")
        ax_p.semilogx(b["f"], b["continuous_phase_deg"][i], color=f"C{i}", lw=1)
        ax_p.semilogx(b["f"], b["discrete_phase_deg"][i], "--", color=f"C{i}", lw=1.2)
    ax_m.set_ylabel(b["magnitude_label"])
    ax_m.set_ylim(*b["y_range_db"])
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel(d["frequency_label"])
    ax_p.set_xlim(b["f"][0], b["f"][-1])
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="x-small", ncol=2)
    ax_m.set_title(f"{d['kind']} controller: {b['title']}", fontsize="small")
    _margins(fig)
    return fig


def sensitivity_plots(data: dict) -> dict[str, bytes]:
    """PNG files of the sensitivity sign-off: ``sensitivity_<type>.png`` (the ISO
    picture), ``sigma_<type>.png`` (σ̄ of S, T, KS) and, for a sampled output feedback,
    ``controller_bode_<type>.png`` (discrete with delay against continuous; the
    continuous controllers are in ``controller_bode.png``); ``data`` is
    ``signoff.sensitivity.plot_data``."""
    files = {}
    for kind, d in data.items():
        files[f"sensitivity_{kind}.png"] = _png(sensitivity_figure(d))
        files[f"sigma_{kind}.png"] = _png(sensitivity_sigma_figure(d))
        if d["bode"] is not None:
            files[f"controller_bode_{kind}.png"] = _png(sampled_controller_bode_figure(d))
    return files


_WHIRL_LINE = {"forward": "-", "backward": "--", "planar": ":"}


def speed_range_figure(d: dict):
    """The closed-loop Campbell diagram of one controller: each tracked mode's damped
    natural frequency (top) and damping ratio (bottom) against speed, forward whirl
    solid, backward dashed, planar dotted, one colour per mode (the damping on a
    symmetric log scale); the 1x line, the least damped and the first unstable pole; from
    ``signoff.speed_range.plot_data``."""
    fig, (ax_f, ax_z) = _figure((10, 8), 2, 1, sharex=True,
                                     gridspec_kw={"height_ratios": [3, 2]})
    colors = colormaps["tab20"].colors
    for i, line in enumerate(d["lines"]):
        style = _WHIRL_LINE.get(line["whirl"], "-")
        color = colors[(2 * i) % 20 if i < 10 else (2 * i + 1) % 20]
        ax_f.plot(line["rpm"], line["frequency_hz"], style, marker=".", ms=4, color=color,
                  label=line["label"])
        ax_z.plot(line["rpm"], line["damping_ratio"], style, marker=".", ms=4, color=color)
    if d["synchronous"] is not None:
        ax_f.plot(*d["synchronous"], "k-.", lw=0.8, label="1x (synchronous)")
    rpm, f, zeta, text = d["least"]
    ax_f.plot([rpm], [f], "*", color="k", ms=11, mfc="none", label=text)
    ax_z.plot([rpm], [zeta], "*", color="k", ms=11, mfc="none")
    if d["unstable"] is not None:
        rpm, f, text = d["unstable"]
        ax_f.plot([rpm], [f], "X", color="red", ms=10, label=text)
    ax_z.axhline(0.0, color="red", lw=0.8)
    ax_f.set_yscale(d["frequency_scale"])
    ax_z.set_yscale("symlog", linthresh=d["damping_linear_within"])
    ax_z.set_ylim(*d["damping_limits"])
    ax_f.set_ylabel(d["frequency_label"])
    ax_z.set_ylabel(d["damping_label"])
    ax_z.set_xlabel(d["speed_label"])
    for ax in (ax_f, ax_z):
        ax.grid(True, alpha=0.3)
    ax_f.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax_f.set_title(d["title"], fontsize="small")
    _margins(fig, right=3.4, top=0.4, bottom=0.55, hspace=0.06)   # the legend at right
    return fig


def speed_range_plots(data: dict) -> dict[str, bytes]:
    """PNG files ``campbell_closed_loop_<type>.png``; ``data`` is
    ``signoff.speed_range.plot_data`` (by controller type)."""
    return {f"campbell_closed_loop_{kind}.png": _png(speed_range_figure(d))
            for kind, d in data.items()}


def unbalance_figure(d: dict):
    """One design's unbalance response over speed: amplitude [µm] (log) at each sensor
    and bearing with the air gaps and backup clearances, phase [deg], control inputs and
    bearing forces; from ``signoff.unbalance.plot_data``."""
    panels = 4 if d["forces"] else 3
    fig, axes = _figure((7.5, 2.4 * panels + 1.0), panels, 1, sharex=True)
    rpm = d["rpm"]
    for j, (name, amp) in enumerate(d["amplitude_um"].items()):
        axes[0].semilogy(rpm, amp, color=f"C{j}", ls="-" if name.startswith("sensor")
                         else "--", label=name)
    for k, (name, level) in enumerate(d["limits_um"]):
        axes[0].axhline(level, color="k" if name.startswith("air") else "0.45",
                        ls=[":", "-."][k % 2], lw=0.9, label=f"{name} {level:g} µm")
    for j, (name, phase) in enumerate(d["phase_deg"].items()):
        axes[1].plot(rpm, phase, color=f"C{j}", lw=1.0, label=name)
    for j, (name, amp) in enumerate(d["inputs"].items()):
        axes[2].plot(rpm, amp, color=f"C{j}", label=name)
    if d["forces"]:
        for j, (name, amp) in enumerate(d["forces"].items()):
            axes[3].plot(rpm, amp, color=f"C{j}", label=name)
        axes[3].set_ylabel("bearing force amplitude [N]")
    axes[0].set_ylabel(d["amplitude_label"], fontsize="small")
    axes[1].set_ylabel("phase [deg]")
    axes[2].set_ylabel(d["input_label"], fontsize="small")
    axes[-1].set_xlabel("speed [rpm]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="x-small", ncol=2)
    axes[0].set_title(d["title"], fontsize="x-small", wrap=True)
    _margins(fig, top=0.5, hspace=0.12)    # room for a title wrapped on three lines
    return fig


def unbalance_plots(data: dict) -> dict[str, bytes]:
    """PNG files: ``unbalance_<type>.png`` for each design; ``data`` is
    ``signoff.unbalance.plot_data(results, inp)``."""
    return {f"unbalance_{d['file_name']}.png": _png(unbalance_figure(d))
            for d in data.values()}


_PANEL_W, _PANEL_H = 4.0, 3.0          # [in]: one panel of summary.png with its labels
_STATE_COLOUR = {"pass": "#d6efd6", "fail": "#f7c9c9", None: "white"}


def _summary_sensitivity(ax, d: dict) -> None:
    for i, a in enumerate(d["axes"]):
        ax.semilogx(d["f"], a["db"], color=f"C{i}", lw=1.0,
                    label=f"{a['name']}: {a['peak_db']:.1f} dB at {a['peak_hz']:.4g} Hz")
    bottom, top = d["y_range_db"]
    edges = [bottom] + d["limits_db"] + [top]
    for value in d["limits_db"]:
        ax.axhline(value, color="k", lw=0.7, ls="--")
    for zone, lo, hi in zip(d["zones"], edges[:-1], edges[1:]):
        ax.text(1.01, (lo + hi) / 2, zone, transform=ax.get_yaxis_transform(),
                ha="left", va="center", fontsize="x-small", fontweight="bold")
    ax.set_ylim(bottom, top)
    ax.set_xlim(d["f"][0], d["f"][-1])
    ax.set_xlabel(d["frequency_label"], fontsize="small")
    ax.set_ylabel(d["magnitude_label"], fontsize="small")
    ax.legend(fontsize="xx-small", loc="lower left")


def _summary_speed_range(ax, d: dict) -> None:
    ax.plot(d["rpm"], d["damping_ratio"], "o-", ms=3, lw=1.0, color="C0")
    ax.plot(*d["least"], "*", color="k", ms=10, mfc="none", label="least damped")
    ax.axhline(0.0, color="red", lw=0.8)
    for rpm in d["unstable_rpm"]:
        ax.axvline(rpm, color="red", lw=0.6, ls=":")
    ax.set_yscale("symlog", linthresh=d["linear_within"])
    ax.set_ylim(*d["y_limits"])
    ax.set_xlabel(d["speed_label"], fontsize="small")
    ax.set_ylabel(d["damping_label"], fontsize="small")
    ax.legend(fontsize="xx-small", loc="upper right")


def _summary_unbalance(ax, d: dict) -> None:
    for j, (name, amp) in enumerate(d["curves"].items()):
        ax.semilogy(d["rpm"], amp, color=f"C{j}", lw=1.0,
                    ls="-" if name.startswith("sensor") else "--", label=name)
    for k, (name, level) in enumerate(d["limits_um"]):
        ax.axhline(level, color="k" if name.startswith("air") else "0.45",
                   ls=[":", "-."][k % 2], lw=0.9, label=f"{name} {level:g} µm")
    ax.set_xlabel(d["speed_label"], fontsize="small")
    ax.set_ylabel(d["amplitude_label"], fontsize="small")
    ax.legend(fontsize="xx-small", loc="lower right", ncol=2)


def _summary_scenarios(ax, d: dict) -> None:
    n = len(d["names"])
    ys = list(range(n))
    cur = [0.0 if v is None else v for v in d["current_percent"]]
    vol = [0.0 if v is None else v for v in d["voltage_percent"]]
    ax.barh([y - 0.2 for y in ys], cur, height=0.38, color="C0", label=d["current_label"])
    ax.barh([y + 0.2 for y in ys], vol, height=0.38, color="C1", label=d["voltage_label"])
    ax.axvline(100.0, color="red", lw=0.9, ls="--")
    top = max(cur + vol + [100.0])
    for y, text, c, v in zip(ys, d["text"], cur, vol):
        ax.text(max(c, v) + 0.02 * top, y, text, va="center", fontsize="xx-small")
    ax.set_xlim(0, 1.6 * top)
    ax.set_yticks(ys)
    ax.set_yticklabels(d["names"], fontsize="x-small")
    ax.set_ylim(n - 0.4, -0.6)
    ax.set_xlabel(d["limit_label"], fontsize="small")
    ax.legend(fontsize="xx-small", loc="lower right")


_SUMMARY_PANELS = {"sensitivity": _summary_sensitivity, "speed_range": _summary_speed_range,
                   "unbalance": _summary_unbalance, "scenarios": _summary_scenarios}


def summary_figure(d: dict):
    """``summary.png``: per design a row of the sign-off panels (|S| per axis with the ISO
    zones, least damping over speed, unbalance amplitude against the gap and clearance,
    the scenarios' peaks against the amplifiers), then the table of every design's
    headline figures and the gates; from ``report_summary.summary_plot_data``. Laid out
    in inches (no measuring pass)."""
    panels, designs = d["panels"], d["designs"]
    ncols = max(len(panels), 1)
    width = max(12.0, ncols * _PANEL_W + 0.4)
    col_w = (width - 0.4) / ncols
    table = d["table"]
    n_rows = len(table["rows"]) + len(d["gates"]) + 1
    table_h = 0.22 * n_rows + 0.3
    height = 0.55 + len(designs) * _PANEL_H * (1 if panels else 0) + table_h + 0.1
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)

    def axes(left, bottom, w, h):                  # [in] -> figure fractions
        return fig.add_axes((left / width, bottom / height, w / width, h / height))

    fig.text(0.5, 1 - 0.3 / height, d["title"], ha="center", va="center",
             fontsize="large", fontweight="bold")
    for i, des in enumerate(designs):
        if not panels:
            break
        bottom = height - 0.55 - (i + 1) * _PANEL_H + 0.55
        for j, name in enumerate(panels):
            ax = axes(0.2 + j * col_w + 0.8, bottom, col_w - 1.05, _PANEL_H - 0.95)
            data = des[name]
            if data is None:
                ax.set_axis_off()
                ax.text(0.5, 0.5, f"{des['kind']}: no {name.replace('_', ' ')} figures",
                        ha="center", va="center", fontsize="small", color="0.4",
                        transform=ax.transAxes)
                continue
            _SUMMARY_PANELS[name](ax, data)
            ax.grid(True, which="both", alpha=0.3)
            ax.tick_params(labelsize="x-small")
            ax.set_title(f"{des['kind']}{' (main)' if des['main'] else ''}: "
                         f"{data['title']}", fontsize="small")
    ax = axes(0.2, 0.1, width - 0.4, table_h - 0.1)
    ax.set_axis_off()
    ncells = len(table["columns"])
    text = [r["cells"] for r in table["rows"]]
    colours = [[_STATE_COLOUR[s] for s in r["states"]] for r in table["rows"]]
    main = next((k for k, des in enumerate(designs) if des["main"]), 0) + 1
    for g in d["gates"]:                           # the main controller's column
        row = [g["cells"][0]] + ["-"] * (ncells - 1)
        row[main] = g["cells"][1]
        text.append(row)
        colours.append(["white"] * ncells)
        colours[-1][main] = _STATE_COLOUR[g["state"]]
    label_w = 0.24
    widths = [label_w] + [(1 - label_w) / (ncells - 1)] * (ncells - 1)
    tab = ax.table(cellText=text, cellColours=colours, colLabels=table["columns"],
                   colWidths=widths, cellLoc="left", loc="upper center",
                   bbox=(0, 0, 1, 1))
    tab.auto_set_font_size(False)
    tab.set_fontsize(7.5)
    return fig


def summary_plots(data: dict) -> dict[str, bytes]:
    """``summary.png`` (the sign-off summary image); ``data`` is
    ``report_summary.summary_plot_data(result)``."""
    return {"summary.png": _png(summary_figure(data))}


# --- sweeps --------------------------------------------------------------------------

def pareto_figure(d: dict):
    """Two figures of every passed point of a sweep, the Pareto front (no other point
    lower in both) joined and marked; from ``sweep.plot_data``'s ``pareto``."""
    fig, ax = _figure((7, 5))
    ax.plot(d["x"], d["y"], "o", ms=4, color="0.6", label="passed points")
    fx = [d["x"][i] for i in d["front"]]
    fy = [d["y"][i] for i in d["front"]]
    ax.plot(fx, fy, "o-", ms=6, color="C3", label=f"Pareto front ({len(fx)} points)")
    ax.set_xscale("log" if d["log_x"] else "linear")
    ax.set_yscale("log" if d["log_y"] else "linear")
    ax.set_xlabel(d["xlabel"])
    ax.set_ylabel(d["ylabel"])
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    _margins(fig, left=1.0, bottom=0.6, top=0.3)
    return fig


def sweep_key_figure(d: dict):
    """Each figure of a sweep's passed points against one swept key, one panel each;
    from one entry of ``sweep.plot_data``'s ``per_key``."""
    n = len(d["panels"])
    fig, axes = _figure((7, 1.9 * n + 0.9), n, 1, sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], d["panels"]):
        ax.plot(panel["x"], panel["y"], "o", ms=4, color="C0")
        ax.set_yscale("log" if panel["log_y"] else "linear")
        ax.set_ylabel(panel["label"], fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xscale("log" if d["log_x"] else "linear")
    axes[-1, 0].set_xlabel(d["key"])
    _margins(fig, left=1.1, bottom=0.6, top=0.3, hspace=0.15)
    return fig


def sweep_plots(data: dict, names: dict[str, str]) -> dict[str, bytes]:
    """PNG files of a sweep: ``pareto.png`` and one per swept key (``names``: key ->
    file name); ``data`` is ``sweep.plot_data``."""
    files = {}
    if data["pareto"] is not None:
        files["pareto.png"] = _png(pareto_figure(data["pareto"]))
    for entry in data["per_key"]:
        files[names[entry["key"]]] = _png(sweep_key_figure(entry))
    return files
