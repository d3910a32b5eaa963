"""The whole pipeline as one library call: ``run(cfg, until=...)``.

model -> design (every controller type asked for, each evaluated on the same cost)
-> simulate. The CLI is a thin layer over this function.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from .config import Config, initial_state
from .cost import evaluate
from .design import design
from .design.weights import resolve_weights
from .model import build_plant
from .simulate import simulate
from .types import Evaluation, Plant, SimResult, Weights

STAGES = ("model", "design", "simulate")


@dataclass(frozen=True)
class RunResult:
    """What a pipeline run produced.

    Parameters
    ----------
    config : Config
        The validated config that was run.
    plant : Plant
        The model.
    weights : Weights
        The cost weights.
    designs : dict of str to Evaluation
        Each controller type, the main one first.
    simulations : dict of str to SimResult
        Responses of each controller (empty unless simulated).
    timings : dict of str to float
        Wall time of each stage [s].
    """

    config: Config
    plant: Plant
    weights: Weights
    designs: dict[str, Evaluation] = field(default_factory=dict)
    simulations: dict[str, SimResult] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def main(self) -> Evaluation:
        """The evaluation of ``controller.type``."""
        return self.designs[self.config.controller.type]

    @property
    def failures(self) -> list[str]:
        """Every failed check, as 'controller: check: detail'."""
        out = [f"{k}: {c.name}: {c.detail}" for k, ev in self.designs.items()
               for c in ev.checks if not c.passed]
        out += [f"{k}: {c.name}: {c.detail}" for k, sim in self.simulations.items()
                for c in sim.checks if not c.passed]
        return out

    @property
    def passed(self) -> bool:
        return not self.failures


def run(cfg: Config, *, until: str = "simulate") -> RunResult:
    """Run the pipeline on a validated config up to and including a stage.

    Parameters
    ----------
    cfg : Config
        Validated config (``ambctl.config.load``).
    until : str
        Last stage to run: ``model``, ``design`` or ``simulate``.

    Returns
    -------
    RunResult
        Everything computed; check ``passed`` before using a design.
    """
    if until not in STAGES:
        raise ValueError(f"unknown stage {until!r}; valid: {', '.join(STAGES)}")
    timings = {}
    t0 = time.perf_counter()
    plant = build_plant(cfg.plant)
    weights = resolve_weights(cfg.weights, plant)
    timings["model"] = time.perf_counter() - t0
    if until == "model":
        return RunResult(cfg, plant, weights, timings=timings)

    x0, u0 = initial_state(cfg, plant)
    t0 = time.perf_counter()
    designs = {kind: evaluate(design(plant, weights, kind=kind), weights, x0, u0)
               for kind in cfg.kinds}
    timings["design"] = time.perf_counter() - t0
    if until == "design" or cfg.simulate is None:
        return RunResult(cfg, plant, weights, designs, timings=timings)

    t0 = time.perf_counter()
    sims = {kind: simulate(ev, weights, x0=x0, u0=u0, t_end=cfg.simulate.t_end,
                           dt=cfg.simulate.dt)
            for kind, ev in designs.items() if ev.cost is not None}
    timings["simulate"] = time.perf_counter() - t0
    return RunResult(cfg, plant, weights, designs, sims, timings)
