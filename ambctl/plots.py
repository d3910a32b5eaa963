"""Plots (matplotlib only here): responses like Houlston et al. figures 3 and 4."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .pipeline import RunResult  # noqa: E402
from .types import SimResult  # noqa: E402


def _displacements(sim: SimResult, result: RunResult):
    """The plotted states: displacements q of a second-order plant, else every state."""
    plant = result.plant
    n = plant.M.shape[0] if plant.M is not None else plant.n_states
    return sim.x[:n], plant.states[:n]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def response_figure(sim: SimResult, result: RunResult):
    """States, force and force rate of one closed-loop response (three panels)."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    x, names = _displacements(sim, result)
    for row, name in zip(x, names):
        axes[0].plot(sim.t, row, label=name)
    for row, name in zip(sim.u, result.plant.inputs):
        axes[1].plot(sim.t, row, label=name)
        axes[2].plot(sim.t, sim.v[list(result.plant.inputs).index(name)], label=f"d{name}/dt")
    axes[0].set_ylabel("state")
    axes[1].set_ylabel("force u")
    axes[2].set_ylabel("force rate du/dt")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small", ncol=3)
    J = result.designs[sim.kind].cost.J
    axes[0].set_title(f"{sim.kind}: response to the initial state, J = {J:.6g}")
    fig.tight_layout()
    return fig


def comparison_figure(result: RunResult):
    """Every simulated controller on one figure: states, force and force rate."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    styles = ["-", "--", ":", "-."]
    for i, (kind, sim) in enumerate(result.simulations.items()):
        ls = styles[i % len(styles)]
        x, names = _displacements(sim, result)
        for j, row in enumerate(x):
            axes[0].plot(sim.t, row, ls, color=f"C{j}", label=f"{kind} {names[j]}")
        for j, name in enumerate(result.plant.inputs):
            axes[1].plot(sim.t, sim.u[j], ls, color=f"C{j}", label=f"{kind} {name}")
            axes[2].plot(sim.t, sim.v[j], ls, color=f"C{j}", label=f"{kind} d{name}/dt")
    axes[0].set_ylabel("state")
    axes[1].set_ylabel("force u")
    axes[2].set_ylabel("force rate du/dt")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    axes[0].set_title(" vs ".join(result.simulations))
    fig.tight_layout()
    return fig


def response_plots(result: RunResult) -> dict[str, bytes]:
    """PNG files: ``response_<type>.png`` for each controller and ``compare.png``."""
    files = {f"response_{kind}.png": _png(response_figure(sim, result))
             for kind, sim in result.simulations.items()}
    if len(result.simulations) > 1:
        files["compare.png"] = _png(comparison_figure(result))
    return files
