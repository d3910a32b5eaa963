"""The whole pipeline as one library call: ``run(cfg, until=...)``, over ``STAGES``.

A stage is one ``Stage``: its name, the config sections it needs (without them it is
skipped), the function that runs it on the run's state, and where its part of the
``--json`` summary and its output files come from (``module:function`` paths into
``ambctl.report``, imported only when asked for). The stages, in order:

- ``model``: the explicit plant, or the FE rotor and its modes at the analysis speeds
  (``analysis.speeds_rpm`` or ``analysis.speed_range``);
- ``reduce``: the rotor's design plant (reduced when ``reduce:`` is given);
- ``check``: the design inputs against the design plant (what ``ambctl validate`` runs);
- ``design``: every controller type asked for, evaluated and checked on the full model;
- ``discretise``: each design realised at ``discretise.rate_hz`` and checked as a
  sampled-data loop;
- ``analyse``: the sign-off figures of every design (``ambctl.signoff``);
- ``simulate``: the responses.

The CLI commands run to a stage (``COMMANDS``). ``ambctl check`` signs off a saved
design: it runs to ``analyse`` with ``run(cfg, saved=...)``, the design stage reading the
controllers of an earlier run's out dir (``ambctl.saved``) instead of designing them (it
is not the ``check`` stage, the design-input check, which ``validate`` runs to). A new stage is one function plus one
``Stage`` entry. python-control and cvxpy are imported only by the design and simulate
stages, so ``run(cfg, until="check")`` (``ambctl validate``) and the model stages stay
light; ``check`` also skips the report-only figures (modes, the reduction's error).
"""

from __future__ import annotations

import time
import typing
from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np

from .config import Config, initial_state
from .design.registry import BEARING_AXES, GENERALIZED_PLANT, PLANT_AND_WEIGHTS
from .design.weights import resolve_weights
from .errors import ConfigError, DesignError, ModelError, Problem, SimulationError
from .model import build_plant
from .types import Evaluation, Plant, SimResult, Weights


@dataclass(frozen=True)
class Stage:
    """One pipeline stage.

    Parameters
    ----------
    name : str
        The stage's name (``run(cfg, until=name)``).
    needs : tuple of str
        Config sections it needs, all of them; without one the stage is skipped.
    run : callable
        ``(state: _State) -> None``: adds its results to the run's state.
    summary : str or None
        ``module:function`` of ``(RunResult, *, source) -> dict or None``: its part of
        the ``--json`` summary, under ``summary_key`` (None: nothing to say).
    summary_key : str
        The key of that part.
    files : str or None
        ``module:function`` of ``(RunResult, *, source, plots) -> dict of str to bytes``:
        its output files.
    """

    name: str
    needs: tuple[str, ...]
    run: Callable
    summary: str | None = None
    summary_key: str = ""
    files: str | None = None

    def applies(self, cfg: Config) -> bool:
        """Whether the config has every section the stage needs."""
        return all(getattr(cfg, section, None) is not None for section in self.needs)

    def summary_of(self, result, *, source: str | None = None) -> dict | None:
        """Its part of the summary (None without one, or when it has nothing to say)."""
        return _load(self.summary)(result, source=source) if self.summary else None

    def files_of(self, result, *, source: str | None, plots: bool) -> dict[str, bytes]:
        """Its output files."""
        return _load(self.files)(result, source=source, plots=plots) if self.files else {}


def _load(path: str) -> Callable:
    import importlib

    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class RunResult:
    """What a pipeline run produced.

    Parameters
    ----------
    config : Config
        The validated config that was run.
    plant : Plant
        The plant the controllers are designed for (reduced, for a reduced rotor).
    weights : Weights or None
        The cost weights (None before the design stage).
    designs : dict of str to Evaluation
        Each controller type, the main one first.
    simulations : dict of str to SimResult
        Responses of each controller (empty unless simulated).
    timings : dict of str to float
        Wall time of each stage [s].
    rotor : RotorModel or None
        The full FE model, for a rotor.
    reduced : ReducedModel or None
        The reduction and its error, when configured.
    modes : tuple of ModeSet
        Modes at each ``analysis.speeds_rpm`` (rotor only), each with its configured
        ``speed_rpm``.
    full_plant : Plant or None
        The full rotor's plant, on which reduced designs are checked.
    errors : dict of str to str
        Controllers whose design or simulation raised a ``DesignError`` or
        ``SimulationError`` (infeasible, solver failure, nothing rebuilt), with the
        reason; they have no entry in ``designs`` (or ``simulations``).
    discrete : dict of str to DiscreteController
        Each design realised at ``discretise.rate_hz`` (empty without ``discretise:``).
    sampled : dict of str to SampledLoop
        Each discrete controller's sampled-data loop, on the full model when there is
        one (else on the design plant); its check ``sampled_loop_stable`` is among the
        design's checks.
    sampled_on : dict of str to str
        ``full model`` or ``design plant``: where each sampled loop was closed.
    nyquist : NyquistReport or None
        The rate against the modes of the full model (of the design plant without one).
    stages : tuple of str
        The stages that ran, in order (a stage whose config sections are missing is
        skipped).
    scenarios : dict of str to dict of str to ScenarioRun
        ``simulate.scenarios``: for each scenario, each discrete controller's run on the
        full rotor model (``simulate.scenario_runs``).
    scenario_inputs : tuple of Scenario
        What each scenario puts in (initial state, disturbance, noise, backup bearings),
        in config order.
    analysis : dict of str to dict
        The sign-off parts (``ambctl.signoff``): by part, its result per controller; a
        result's ``checks`` (a tuple of ``Check``, when it has them) are among the
        ``failures``.
    gates : tuple of GateResult
        The ``checks:`` gates on the main controller (``ambctl.gates``), evaluated on
        what the run computed.
    saved : SavedRun or None
        The design source: None when the design stage designed the controllers, the
        saved run (``ambctl.saved``) they were read from otherwise (``ambctl check``).
    warnings : tuple of str
        What the run did differently from what the config says (e.g. the saved
        discrete controllers used instead of the config's ``discretise:``).
    """

    config: Config
    plant: Plant
    weights: Weights | None = None
    designs: dict[str, Evaluation] = field(default_factory=dict)
    simulations: dict[str, SimResult] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    rotor: object = None
    reduced: object = None
    modes: tuple = ()
    full_plant: Plant | None = None
    errors: dict[str, str] = field(default_factory=dict)
    discrete: dict = field(default_factory=dict)
    sampled: dict = field(default_factory=dict)
    sampled_on: dict = field(default_factory=dict)
    nyquist: object = None
    stages: tuple[str, ...] = ()
    scenarios: dict = field(default_factory=dict)
    scenario_inputs: tuple = ()
    analysis: dict = field(default_factory=dict)
    gates: tuple = ()
    saved: object = None
    warnings: tuple = ()

    @property
    def main(self) -> Evaluation | None:
        """The evaluation of ``controller.type`` (None if its design raised an error)."""
        return self.designs.get(self.config.controller.type)

    @property
    def failures(self) -> list[str]:
        """Every failed check, as 'controller: check: detail' (the designs', the
        simulations', the scenarios' and the sign-off parts')."""
        out = [f"{k}: {msg}" for k, msg in self.errors.items()]
        out += [f"{k}: {c.name}: {c.detail}" for k, ev in self.designs.items()
                for c in ev.checks if not c.passed]
        out += [f"{k}: {c.name}: {c.detail}" for k, sim in self.simulations.items()
                for c in sim.checks if not c.passed]
        out += [f"{k}: scenario {name!r}: {c.name}: {c.detail}"
                for name, runs in self.scenarios.items() for k, sr in runs.items()
                for c in sr.checks if not c.passed]
        # a sign-off part's result may carry checks (a tuple of Check): they fail the run
        out += [f"{k}: {c.name}: {c.detail}" for results in self.analysis.values()
                for k, res in results.items() for c in getattr(res, "checks", ())
                if not c.passed]
        out += [f"checks.{g.name}: {g.detail}" for g in self.gates if not g.passed]
        return out

    @property
    def passed(self) -> bool:
        return not self.failures


@dataclass
class _State:
    """What a run has computed so far (mutable within ``run``; a ``RunResult`` after)."""

    cfg: Config
    until: str
    plant: Plant | None = None
    weights: Weights | None = None
    designs: dict = field(default_factory=dict)
    simulations: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    rotor: object = None
    reduced: object = None
    modes: tuple = ()
    full_plant: Plant | None = None
    errors: dict = field(default_factory=dict)
    discrete: dict = field(default_factory=dict)
    sampled: dict = field(default_factory=dict)
    sampled_on: dict = field(default_factory=dict)
    nyquist: object = None
    stages: tuple = ()
    scenarios: dict = field(default_factory=dict)
    scenario_inputs: tuple = ()
    analysis: dict = field(default_factory=dict)
    gates: tuple = ()
    saved: object = None
    warnings: tuple = ()
    projection: np.ndarray | None = None
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None
    progress: Callable | None = None

    @property
    def figures(self) -> bool:
        """Whether report-only figures are computed (not by ``check``, i.e. validate)."""
        return self.until != "check"

    def result(self) -> RunResult:
        names = {f.name for f in fields(RunResult)} - {"config"}
        return RunResult(config=self.cfg,
                         **{k: v for k, v in vars(self).items() if k in names})


def _model(st: _State) -> None:
    """The explicit plant, or the FE rotor (and its modes at the analysis speeds)."""
    cfg = st.cfg
    t0 = time.perf_counter()
    if cfg.rotor is None:
        st.plant = build_plant(cfg.plant)
        st.timings["model"] = time.perf_counter() - t0
        return
    from dataclasses import replace

    from .model.modes import campbell, mode_count_problem
    from .model.rotor import RPM, build_rotor, rotor_plant

    st.rotor = build_rotor(cfg.rotor)
    st.plant = st.full_plant = rotor_plant(st.rotor)      # the reduce stage may reduce it
    st.projection = np.eye(st.plant.n_states)
    st.timings["model"] = time.perf_counter() - t0
    if not st.figures:                          # validate checks the count, computes none
        problem = (mode_count_problem(st.rotor, cfg.analysis.modes)
                   if cfg.analysis is not None else None)
        if problem is not None:
            raise ConfigError(cfg.source, [problem])
        return
    if cfg.analysis is not None or st.until in ("model", "reduce"):
        t0 = time.perf_counter()
        analysis = cfg.analysis
        speeds = analysis.speeds if analysis else (cfg.rotor.speed_rpm,)
        n_modes = analysis.modes if analysis else None
        st.modes = tuple(replace(ms, speed_rpm=rpm) for ms, rpm in zip(
            campbell(st.rotor, [s * RPM for s in speeds], n_modes=n_modes), speeds))
        st.timings["modes"] = time.perf_counter() - t0


def _reduce(st: _State) -> None:
    """The rotor's design plant: reduced when ``reduce:`` is given (else the full one, as
    the model stage left it)."""
    cfg = st.cfg
    if cfg.reduce is None:
        return
    from .reduce import reduce

    t0 = time.perf_counter()
    r = cfg.reduce
    # the reduction's error is a figure of the reports, not a check: validate skips it
    st.reduced = reduce(st.rotor, method=r.method, masters=r.masters, modes=r.modes,
                        order=r.order, error_up_to_hz=r.error_up_to_hz, errors=st.figures)
    st.timings["reduce"] = time.perf_counter() - t0
    st.plant, st.full_plant = st.reduced.plant, st.reduced.full
    st.projection = st.reduced.projection


def _check(st: _State) -> None:
    """The design inputs against the design plant (an explicit plant's were checked by
    ``config.load``; a rotor's need its (reduced) model). The synthesis assumptions are
    checked on ``plant.generalized``; a mixed-sensitivity plant is built (by
    python-control) only by the design stage."""
    from .config.checks import check_design

    cfg, plant = st.cfg, st.plant
    t0 = time.perf_counter()
    if cfg.rotor is not None:
        problems = check_design(cfg, plant)
        if problems:
            raise ConfigError(cfg.source, problems)
        _check_bearing_axes(cfg, st.rotor)
        st.x0, st.u0 = _rotor_initial_state(cfg, plant, st.full_plant, st.projection)
    else:
        st.x0, st.u0 = initial_state(cfg, plant)
    # validate checks them here; the design stage checks them before it synthesises
    if st.until == "check" and cfg.plant is not None and cfg.plant.generalized is not None:
        P = generalized_plant(cfg, plant)
        problems = [p for kind in cfg.kinds for p in _assumption_problems(cfg, kind, P)]
        if problems:
            raise ConfigError(cfg.source, problems)
    st.timings["check"] = time.perf_counter() - t0


def _design(st: _State) -> None:
    """Every controller type asked for; a design error is recorded, not raised. With
    the design source "saved" (``ambctl check``), the saved controllers instead."""
    from .design.registry import STATE_FEEDBACK, names

    if st.saved is not None:
        _load_saved(st)
        return
    cfg = st.cfg
    state_fb = [k for k in cfg.kinds if k in names(STATE_FEEDBACK)]
    st.weights = resolve_weights(cfg.weights, st.plant) if state_fb else None
    t0 = time.perf_counter()
    stage_line = getattr(st.progress, "stage", None)
    for kind in cfg.kinds:
        say = (None if stage_line is None else
               (lambda msg, kind=kind: stage_line(f"design {kind}: {msg}")))
        try:
            st.designs[kind] = _design_one(cfg, kind, st.plant, st.full_plant, st.weights,
                                           st.x0, st.u0, st.projection, st.rotor,
                                           progress=say)
        except DesignError as exc:
            st.errors[kind] = f"design error: {exc}"
    st.timings["design"] = time.perf_counter() - t0


def _load_saved(st: _State) -> None:
    """The design stage with the design source "saved": the saved controllers, matched
    to the config's plant by signal names and units (``ambctl.saved``), closed on the
    design plant and checked on the full model."""
    from .design.registry import STATE_FEEDBACK, get
    from .errors import SavedDesignError
    from .saved import evaluations, match_problems, state_warnings

    cfg, saved = st.cfg, st.saved
    t0 = time.perf_counter()
    if cfg.plant is not None and cfg.plant.generalized is not None:
        raise SavedDesignError(cfg.source, [Problem(
            "plant.generalized", "a saved design is checked on a plant with sensors or "
            "states (plant.second_order, plant.state_space, rotor), not on a generalised "
            "plant")])
    problems = match_problems(saved, cfg, st.plant)
    if problems:
        raise SavedDesignError(saved.gains_file, problems)
    st.warnings += state_warnings(saved, cfg, st.plant)
    state_fb = [k for k in cfg.kinds if k in saved.controllers
                and get(k).family == STATE_FEEDBACK]
    if state_fb and cfg.weights is not None:
        st.weights = resolve_weights(cfg.weights, st.plant)
    st.designs = evaluations(cfg, saved, st.plant, st.full_plant, st.projection, st.rotor,
                             weights=st.weights, x0=st.x0, u0=st.u0)
    st.timings["design"] = time.perf_counter() - t0


def _discretise(st: _State) -> None:
    """Each design at the DSP's rate, checked as a sampled-data loop (a saved discrete
    controller as saved: what the DSP runs)."""
    if not st.designs:
        return
    t0 = time.perf_counter()
    given = {} if st.saved is None else {
        k: sc.discrete for k, sc in st.saved.controllers.items()
        if sc.discrete is not None}
    st.designs, sampled = _discretise_all(st.cfg, st.designs, st.plant, st.full_plant,
                                          st.projection, st.rotor, given=given)
    for name, value in sampled.items():
        setattr(st, name, value)
    st.timings["discretise"] = time.perf_counter() - t0


def _analyse(st: _State) -> None:
    """The sign-off parts (``ambctl.signoff.PARTS``) on every design."""
    if not st.designs:
        return
    from .signoff import AnalysisInput, analyse

    t0 = time.perf_counter()
    full = st.full_plant if st.full_plant is not None else st.plant
    st.analysis = analyse(AnalysisInput(
        config=st.cfg, rotor=st.rotor, plant=st.plant, full_plant=full,
        projection=st.projection, designs=st.designs, discrete=st.discrete,
        sampled=st.sampled))
    st.timings["analyse"] = time.perf_counter() - t0


def _simulate(st: _State) -> None:
    """Each state-feedback design's continuous loop from ``simulate.initial``, with its
    eq.-(7) cost; and each ``simulate.scenarios`` entry with every discrete controller
    on the full rotor model."""
    from .simulate import simulate

    cfg = st.cfg
    t0 = time.perf_counter()
    if cfg.simulate.initial is not None:
        for kind, ev in st.designs.items():
            if not (isinstance(ev, Evaluation) and ev.cost is not None):
                continue
            try:
                st.simulations[kind] = simulate(ev, st.weights, x0=st.x0, u0=st.u0,
                                                t_end=cfg.simulate.t_end,
                                                dt=cfg.simulate.dt)
            except SimulationError as exc:
                st.errors[kind] = f"simulation error: {exc}"
    if cfg.simulate.scenarios and st.rotor is not None:
        _scenarios(st)
    st.timings["simulate"] = time.perf_counter() - t0


def _scenarios(st: _State) -> None:
    """Every scenario with every discrete controller whose design passed its checks,
    on the full model at the scenario's speed."""
    from .design.registry import get
    from .model.rotor import rotor_plant
    from .simulate import build_scenarios
    from .simulate.scenario_runs import run_scenario

    cfg = st.cfg
    scenarios = build_scenarios(cfg, st.rotor)
    st.scenario_inputs = scenarios
    kinds = [k for k, ev in st.designs.items() if k in st.discrete and ev.passed]
    total, done = len(scenarios) * len(kinds), 0
    plants: dict[float, Plant] = {}
    for sc in scenarios:
        if sc.speed not in plants:
            plants[sc.speed] = rotor_plant(st.rotor, sc.speed)
        runs = {}
        for kind in kinds:
            sensor_error = get(kind).measures == "sensor_error"
            try:
                runs[kind] = run_scenario(
                    sc, st.discrete[kind], kind=kind, model=st.rotor, rotor=cfg.rotor,
                    plant=plants[sc.speed], sensor_error=sensor_error,
                    projection=st.projection,
                    weights=None if sensor_error else st.weights)
            except SimulationError as exc:
                st.errors[kind] = f"scenario {sc.name!r}: simulation error: {exc}"
            done += 1
            if st.progress is not None:
                st.progress(done, total, f"{sc.name} ({kind})")
        st.scenarios[sc.name] = runs


STAGES: tuple[Stage, ...] = (
    Stage("model", (), _model, "ambctl.report:model_part", "modes",
          "ambctl.report:model_files"),
    Stage("reduce", ("rotor",), _reduce, "ambctl.report:reduction_part", "reduction",
          "ambctl.report:reduction_files"),
    Stage("check", (), _check),
    Stage("design", ("controller",), _design, "ambctl.report:design_part", "design",
          "ambctl.report:design_files"),
    Stage("discretise", ("controller", "discretise"), _discretise),
    Stage("analyse", ("controller",), _analyse, None, "",
          "ambctl.report:analysis_files"),
    Stage("simulate", ("controller", "simulate"), _simulate,
          "ambctl.report:simulation_part", "simulation",
          "ambctl.report:simulation_files"),
)

#: the CLI commands: the stage each runs to, and the config sections it requires.
#: ``check`` (the command) signs off a saved design: it runs to ``analyse`` with the
#: design source "saved" (``SAVED_COMMANDS``); the stage ``check`` is the design-input
#: check that ``validate`` runs to (and every other command runs through).
COMMANDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "validate": ("check", ()),
    "model": ("reduce", ("rotor",)),
    "design": ("analyse", ("controller",)),
    "simulate": ("simulate", ("controller", "simulate")),
    "check": ("analyse", ("controller",)),
}

#: the commands whose design stage reads a saved design (``ambctl.saved``) instead
SAVED_COMMANDS = frozenset({"check"})


def stage(name: str) -> Stage:
    """The stage called ``name``.

    Parameters
    ----------
    name : str
        One of the ``STAGES``' names.

    Returns
    -------
    Stage

    Raises
    ------
    ValueError
        For an unknown name, listing the valid ones.
    """
    for s in STAGES:
        if s.name == name:
            return s
    raise ValueError(f"unknown stage {name!r}; valid: {', '.join(s.name for s in STAGES)}")


def _as_config_error(cfg: Config, exc: ConfigError | ModelError) -> Exception:
    """A model-stage error about a config field as a ``ConfigError`` of the config file,
    at the field's path; any other error as it is."""
    from .errors import SavedDesignError

    if isinstance(exc, SavedDesignError):   # about a saved file, not the config
        return exc
    if isinstance(exc, ConfigError):
        return exc if exc.source == cfg.source else ConfigError(cfg.source,
                                                                list(exc.problems))
    if exc.path:
        return ConfigError(cfg.source, [Problem(exc.path, exc.message)])
    return exc


def _rotor_initial_state(cfg: Config, plant: Plant, full: Plant, projection):
    ini = cfg.simulate.initial if cfg.simulate else None
    if ini is None or ini.velocity is None:
        return initial_state(cfg, plant)
    if projection is None:
        raise ConfigError(cfg.source, [Problem("simulate.initial.velocity",
                                               "a balanced model's states are not physical: "
                                               "give simulate.initial.x instead")])
    nq = full.M.shape[0]
    x_full = np.zeros(full.n_states)
    for k, name in enumerate(full.states[:nq]):
        direction = name.rsplit(".", 1)[-1]
        if direction in ("x", "y"):
            x_full[nq + k] = getattr(ini.velocity, direction)
    u0 = np.zeros(plant.n_inputs) if ini.u is None else np.array(ini.u, dtype=float)
    return projection @ x_full, u0


def generalized_plant(cfg: Config, plant: Plant):
    """The generalised plant an output-feedback design is synthesised on.

    Parameters
    ----------
    cfg : Config
        The config (``plant.generalized``, or the mixed-sensitivity weights W1-W3 or
        their requirements, and ``scaling:``).
    plant : Plant
        The (reduced) plant with sensors, for mixed sensitivity.

    Returns
    -------
    GeneralizedPlant
        ``synthesis_inputs(cfg, plant).plant``: for mixed sensitivity, that of the scaled
        plant (``ambctl.design.scaling``; the plant itself with ``scaling: none``).
    """
    return synthesis_inputs(cfg, plant).plant


@dataclass(frozen=True)
class SynthesisInputs:
    """What a synthesis on a generalised plant is given (``synthesis_inputs``).

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalised plant (of the scaled plant, for mixed sensitivity).
    scaling : Scaling or None
        The plant's scaling (None for ``plant.generalized``).
    weights : ResolvedWeights or None
        The weights applied (None for ``plant.generalized``).
    """

    plant: object
    scaling: object = None
    weights: object = None
    delay: object = None


def synthesis_inputs(cfg: Config, plant: Plant, kind: str | None = None) -> SynthesisInputs:
    """The generalised plant an output-feedback design is synthesised on, with the
    scaling (``ambctl.design.scaling``) and the weights (``design.weights``) it has.

    Parameters
    ----------
    cfg : Config
        The config (``plant.generalized``, or the mixed-sensitivity weights and
        ``scaling:``).
    plant : Plant
        The (reduced) physical plant with sensors, for mixed sensitivity.
    kind : str, optional
        The controller type designed (default ``controller.type``): with
        ``discretise.design_for_delay`` on for it (``design.delay.delay_model``), the
        scaled plant gets the DSP's delay as a Padé approximation at its inputs before
        the weights are applied.

    Returns
    -------
    SynthesisInputs
        ``delay`` the ``DelayModel`` (None for ``plant.generalized``).
    """
    from .design.delay import delay_model, with_input_delay
    from .design.generalized import from_matrices, mixed_sensitivity
    from .design.scaling import resolve_scaling, scale_plant
    from .design.weights import resolve_filters

    if cfg.plant is not None and cfg.plant.generalized is not None:
        g = cfg.plant.generalized
        return SynthesisInputs(from_matrices(
            {k: getattr(g, k) for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21",
                                        "D22")}, u=plant.inputs))
    scaling = resolve_scaling(cfg, plant)
    w = resolve_filters(cfg.weights, scaling)
    kind = kind if kind is not None else (cfg.controller.type if cfg.controller else None)
    delay = delay_model(cfg, kind) if kind is not None else None
    G = scale_plant(plant, scaling)
    if delay is not None and delay.applied:
        from dataclasses import replace

        G = with_input_delay(G, delay.delay_s, delay.pade_order)
        delay = replace(delay, states=G.n_states - plant.n_states)
    P = mixed_sensitivity(G, W1=w.W1, W2=w.W2, W3=w.W3)
    return SynthesisInputs(P, scaling, w, delay)


def _assumption_problems(cfg: Config, kind: str, P) -> list[Problem]:
    """The synthesis assumptions of an output-feedback ``kind`` that P violates."""
    from .design.generalized import check_assumptions

    from .design.registry import get

    method = get(kind).method(cfg.controller)
    return [Problem("plant" if cfg.plant else "weights", f"{kind} ({method}) needs {v}")
            for v in check_assumptions(P, method)]


def _output_feedback(cfg: Config, kind: str, plant: Plant, full: Plant | None, rotor=None,
                     progress: Callable | None = None):
    """Design an output-feedback controller, checked on the full model if there is one;
    ``progress`` (a line per step) goes to design functions that take it."""
    from dataclasses import replace

    from .cost import full_model_check
    import inspect

    from .design.registry import get
    from .design.scaling import unscale

    ctype = get(kind)
    given = synthesis_inputs(cfg, plant, kind)
    P = given.plant
    violated = _assumption_problems(cfg, kind, P)
    if violated:
        raise ConfigError(cfg.source, violated)
    design = ctype.design_function()
    extra = ({"progress": progress} if progress is not None
             and "progress" in inspect.signature(design).parameters else {})
    ev = design(P, **ctype.options(cfg.controller), **extra)
    # the controller in physical units, the record with the plant the synthesis got
    ev = unscale(ev, given.scaling, plant, weights=given.weights,
                 design_speed_rpm=cfg.rotor.speed_rpm if cfg.rotor is not None else None,
                 delay=given.delay)
    if full is not None and full.Cy is not None and cfg.rotor is not None:
        ev = replace(ev, checks=ev.checks + (full_model_check(
            ev.controller, full, rotor=rotor, advice=_advice(cfg, full, sampled=False)),))
    if cfg.rotor is not None:
        from .advice import bandwidth_warning, current_warning

        for warning in (bandwidth_warning(cfg, plant), current_warning(cfg)):
            if warning:
                ev = _with_note(ev, warning)
    return ev


#: the stages whose results a sweep may share between its points, and the config
#: sections each reads (``prepare``): a sweep that changes none of them runs them once
SHAREABLE: dict[str, tuple[str, ...]] = {
    "model": ("plant", "rotor", "analysis"),
    "reduce": ("plant", "rotor", "analysis", "reduce"),
}

#: the run state's fields that the shareable stages set
_PREPARED_FIELDS = ("plant", "rotor", "reduced", "modes", "full_plant", "projection")


@dataclass(frozen=True)
class Prepared:
    """The results of the leading stages of a run, to be shared by several runs whose
    configs differ only outside the sections those stages read (``SHAREABLE``).

    Parameters
    ----------
    stages : tuple of str
        The stages that were run (a stage skipped for a missing section is listed too).
    until : str
        The last stage the runs that use it go to (the model stage's figures depend on
        it).
    fields : dict of str to object
        The run state those stages left (plant, rotor, reduced model, modes, full plant,
        projection).
    timings : dict of str to float
        Their wall times [s].
    """

    stages: tuple[str, ...]
    until: str
    fields: dict
    timings: dict


def shareable_stages(sections: typing.Iterable[str]) -> tuple[str, ...]:
    """The leading stages of ``STAGES`` that read none of the given config sections.

    Parameters
    ----------
    sections : iterable of str
        The top-level config sections that differ between the runs (e.g. those a sweep
        changes: ``weights``, ``controller``).

    Returns
    -------
    tuple of str
        E.g. ``("model", "reduce")`` for a sweep of weights; ``()`` when the first stage
        reads one of them.
    """
    changed = set(sections)
    out = []
    for s in STAGES:
        reads = SHAREABLE.get(s.name)
        if reads is None or changed & set(reads):
            break
        out.append(s.name)
    return tuple(out)


def prepare(cfg: Config, *, until: str, stages: typing.Sequence[str],
            figures: bool = True) -> Prepared:
    """Run the leading, shareable stages once (``run(cfg, prepared=...)`` goes on from
    there).

    Parameters
    ----------
    cfg : Config
        A validated config; the sections the stages read must be those of every run the
        result is used for.
    until : str
        The last stage those runs go to.
    stages : sequence of str
        The stages to run, a prefix of ``shareable_stages``.
    figures : bool
        Also compute their report-only figures (the modes at the analysis speeds, the
        reduction's error), as ``run`` does; False skips them (as ``validate`` does),
        for runs whose reports leave those stages' parts out.

    Returns
    -------
    Prepared

    Raises
    ------
    ConfigError
        As ``run`` (a model that cannot be built because of a config field).
    ModelError
        As ``run``.
    """
    from .config import mark_overrides

    names = tuple(stages)
    unknown = [n for n in names if n not in SHAREABLE]
    if unknown:
        raise ValueError(f"stages {unknown} cannot be shared; shareable: "
                         f"{', '.join(SHAREABLE)}")
    st = _State(cfg, until if figures else "check")
    try:
        for s in STAGES:
            if s.name not in names:
                break
            if s.applies(cfg):
                try:
                    s.run(st)
                except (ConfigError, ModelError) as exc:
                    raise _as_config_error(cfg, exc) from None
    except ConfigError as exc:
        raise mark_overrides(exc, cfg.overrides) from None
    return Prepared(stages=names, until=until,
                    fields={k: getattr(st, k) for k in _PREPARED_FIELDS},
                    timings=dict(st.timings))


def _advice(cfg: Config, full, *, sampled: bool, delay=None):
    """``(LoopPole) -> str``: what to change when a loop on the full model fails
    (``ambctl.advice.mode_advice``)."""
    from .advice import mode_advice

    return lambda pole: mode_advice(cfg, pole, full, sampled=sampled, delay=delay)


def _with_note(ev: Evaluation, note: str) -> Evaluation:
    """The evaluation with a note added to its design record's notes."""
    from dataclasses import replace

    d = ev.design
    if d is None or not hasattr(d, "notes"):
        return ev
    return replace(ev, controller=replace(ev.controller, design=replace(
        d, notes=tuple(d.notes) + (note,))))


def run(cfg: Config, *, until: str = "simulate", progress: Callable | None = None,
        saved=None, prepared: Prepared | None = None) -> RunResult:
    """Run the pipeline on a validated config up to and including a stage.

    Parameters
    ----------
    cfg : Config
        Validated config (``ambctl.config.load``).
    until : str
        Last stage to run, one of ``STAGES``: ``model``, ``reduce``, ``check``,
        ``design``, ``discretise``, ``analyse`` or ``simulate``. ``check`` builds the model and the
        reduced plant (without the modes and the reduction's error, which only the
        reports use), checks the design inputs against it (weights, stabilisability,
        detectability, initial state) and designs nothing: what ``ambctl validate`` runs.
    progress : callable, optional
        ``(done, total, label)``, called as each simulation scenario finishes (the CLI
        draws a progress bar from it). If it also has a method ``stage(label)``, that is
        called with a line for each step of the output-feedback designs (the γ search's
        Riccati tests, the SDPs), e.g. ``design hinf: γ step 3: 1.2345 feasible``.
    saved : SavedRun, optional
        The design source "saved" (``ambctl.saved.read_saved``; ``ambctl check``): the
        design stage takes these controllers instead of designing, the discretise
        stage uses their saved discrete algorithms (the config's ``discretise:`` is
        replaced by theirs, with a warning when it differed), and the result's
        ``saved`` and ``warnings`` say so.
    prepared : Prepared, optional
        The results of the leading stages (``prepare``), made on a config that has the
        same sections as this one where those stages read it: they are not run again.

    Returns
    -------
    RunResult
        Everything computed; check ``passed`` before using a design.

    Raises
    ------
    ConfigError
        When the design inputs do not fit the (reduced) plant (stage ``check`` and later),
        or the model or the reduction cannot be built because of a config field (e.g.
        ``reduce.order``, ``analysis.modes``, ``rotor.damping.modal``): the problem names
        the field, and the source is the config file (``cfg.source``).
    ModelError
        When the model or the reduction cannot be built for another reason.
    SavedDesignError
        With ``saved``: when the saved controllers do not fit the config's plant, or the
        config's ``controller.type`` is not among them (its source is the saved file).
    """
    from .config import mark_overrides

    last = stage(until)
    warnings: tuple = ()
    if saved is not None:
        from .errors import SavedDesignError
        from .saved import effective_config, kind_problems

        problems = kind_problems(saved, cfg) if cfg.controller is not None else []
        if problems:
            raise SavedDesignError(saved.design_file, problems)
        cfg, warnings = effective_config(cfg, saved)
    st = _State(cfg, until, progress=progress, saved=saved, warnings=warnings)
    ran = []
    done: tuple[str, ...] = ()
    if prepared is not None:
        if prepared.until != until:
            raise ValueError(f"prepared for until={prepared.until!r}, run with "
                             f"until={until!r}")
        for name, value in prepared.fields.items():
            setattr(st, name, value)
        st.timings.update(prepared.timings)
        done = prepared.stages
    try:
        for s in STAGES:
            if s.name in done:
                if s.applies(cfg):
                    ran.append(s.name)
            elif s.applies(cfg):
                try:
                    s.run(st)
                except (ConfigError, ModelError) as exc:
                    raise _as_config_error(cfg, exc) from None
                ran.append(s.name)
            if s is last:
                break
    except ConfigError as exc:
        raise mark_overrides(exc, cfg.overrides) from None
    st.stages = tuple(ran)
    result = st.result()
    if cfg.checks is not None and "design" in ran:
        from dataclasses import replace

        from .gates import evaluate

        result = replace(result, gates=evaluate(result, cfg.checks))
    return result


def _state_feedback(cfg: Config, kind: str, plant: Plant, full, weights, x0, u0,
                    projection, rotor):
    """A state feedback, evaluated on the eq.-(7) cost and checked on the full model."""
    from dataclasses import replace

    from .cost import evaluate, full_model_check
    from .design.registry import get

    ev = evaluate(get(kind).design_function()(plant, weights), plant, weights, x0, u0)
    if cfg.rotor is not None and projection is not None:
        ev = replace(ev, checks=ev.checks + (full_model_check(
            ev.controller, full, projection, rotor=rotor,
            advice=_advice(cfg, full, sampled=False)),))
    return ev


def _generalized(cfg: Config, kind: str, plant: Plant, full, weights, x0, u0,
                 projection, rotor, progress=None):
    """An output feedback designed on a generalised plant."""
    return _output_feedback(cfg, kind, plant, full, rotor, progress=progress)


def _rate_hz(cfg: Config) -> float | None:
    return cfg.discretise.rate_hz if cfg.discretise is not None else None


def _check_bearing_axes(cfg: Config, rotor) -> None:
    """The check stage's part of the per-bearing-axis types (``pid``): their settings
    against the model (pairing, the tuning rule's needs), as a ``ConfigError``."""
    from .design.registry import get

    problems = []
    for kind in cfg.kinds:
        ctype = get(kind)
        if ctype.designed_on != BEARING_AXES or ctype.check is None:
            continue
        try:
            ctype.check_function()(rotor, rate_hz=_rate_hz(cfg),
                                   **ctype.options(cfg.controller))
        except ConfigError as exc:
            problems += [p for p in exc.problems if p not in problems]
    if problems:
        raise ConfigError(cfg.source, problems)


def _bearing_axes(cfg: Config, kind: str, plant: Plant, full, weights, x0, u0,
                  projection, rotor):
    """One controller per bearing axis on the rotor's sensors (``pid``), checked on the
    full model, and on the eq.-(7) cost when the config has the weights (a state-feedback
    design to compare with) and an initial state."""
    from dataclasses import replace

    from .cost import full_model_check, with_cost
    from .design.registry import get

    ctype = get(kind)
    ev = ctype.design_function()(plant, rotor, rate_hz=_rate_hz(cfg),
                                 **ctype.options(cfg.controller))
    if full is not None and full.Cy is not None:
        ev = replace(ev, checks=ev.checks + (full_model_check(
            ev.controller, full, rotor=rotor, advice=_advice(cfg, full, sampled=False)),))
    if weights is not None and x0 is not None:
        ev = with_cost(ev, weights, x0, u0)
    return ev


#: the design step of each kind of design input (``design.registry``)
_DESIGN_STEPS = {PLANT_AND_WEIGHTS: _state_feedback, GENERALIZED_PLANT: _generalized,
                 BEARING_AXES: _bearing_axes}


def _design_one(cfg: Config, kind: str, plant: Plant, full, weights, x0, u0, projection,
                rotor, progress=None):
    """One controller type, designed, evaluated and checked on the full model
    (``progress``: a line per step, for the generalised-plant designs)."""
    from .design.registry import get

    step = _DESIGN_STEPS[get(kind).designed_on]
    extra = {"progress": progress} if step is _generalized and progress else {}
    return step(cfg, kind, plant, full, weights, x0, u0, projection, rotor, **extra)


def _sampled_plant(cfg: Config, ev: Evaluation, plant: Plant, full, projection):
    """Where a design's sampled loop is closed: (A, B, C, D, measurement sign, the
    continuous loop's poles on the same plant, 'full model' or 'design plant').

    Output feedback measures e = -sensors (sign -1, C = Cy); a generalised plant's
    controller measures y = C2 x + D22 u (sign +1). State feedback measures the states:
    x_r = P x_full on the full model (as ``loop.measurement``), x on the design plant.
    """
    from .design.registry import OUTPUT_FEEDBACK, get
    from .loop import close

    K = ev.controller
    if get(K.kind).family == OUTPUT_FEEDBACK:
        if cfg.plant is not None and cfg.plant.generalized is not None:
            P = generalized_plant(cfg, plant)       # u = K y, the lower LFT
            return P.A, P.B2, P.C2, P.D22, 1, ev.poles, "design plant"
        if full is not None and full.Cy is not None and cfg.rotor is not None:
            return full.A, full.B, full.Cy, None, -1, close(K, full).poles, "full model"
        return plant.A, plant.B, plant.Cy, None, -1, close(K, plant).poles, "design plant"
    if full is not None and projection is not None and cfg.rotor is not None:
        return (full.A, full.B, projection, None, 1,
                close(K, full, projection=projection).poles, "full model")
    return (plant.A, plant.B, np.eye(plant.n_states), None, 1, close(K, plant).poles,
            "design plant")


#: the sign an implementation must get right, in design.json and controller.h
SENSOR_ERROR_NOTE = ("the inputs are the errors e = r - y, y the sensor signals: with a zero "
                     "reference, feed the controller MINUS the measured sensor signals")


def _discretise_all(cfg: Config, designs: dict, plant: Plant, full, projection,
                    rotor=None, given: dict | None = None):
    """Each design realised at the configured rate and checked as a sampled-data loop.

    Returns the evaluations with the check ``sampled_loop_stable`` added (or a failed
    ``discretise`` check when the controller cannot be realised or the loop is
    ill-posed) and the ``RunResult`` fields ``discrete``, ``sampled``, ``sampled_on``
    and ``nyquist``. ``given``: discrete controllers to use as they are (a saved
    design's), by type.
    """
    from dataclasses import replace

    from .design.registry import STATE_FEEDBACK, get
    from .discretise import (discretise, discretise_state_feedback, nyquist_check,
                             sampled_check, sampled_loop)
    from .loop_modes import rotor_states
    from .types import Check

    d = cfg.discretise
    opts = dict(rate_hz=d.rate_hz, method=d.method, prewarp_hz=d.prewarp_hz,
                delay_samples=d.delay_samples)
    out, discrete, sampled, where = {}, {}, {}, {}
    given = given or {}
    for kind, ev in designs.items():
        K = ev.controller
        try:
            Kd = given.get(kind)
            if Kd is None and get(K.kind).family == STATE_FEEDBACK:
                Kd = discretise_state_feedback(K, **opts)
            A, B, C, D, sign, cont, on = _sampled_plant(cfg, ev, plant, full, projection)
            if Kd is None:
                notes = (SENSOR_ERROR_NOTE,) if sign < 0 else ()
                Kd = discretise(K, **opts, notes=notes)
            loop = sampled_loop(A, B, C, D, Kd, measurement_sign=sign)
        except DesignError as exc:
            detail = str(exc).removeprefix("discretise: ")
            out[kind] = replace(ev, checks=ev.checks + (Check("discretise", False,
                                                              detail),))
            continue
        discrete[kind], sampled[kind], where[kind] = Kd, loop, on
        full_model = on == "full model"
        check = sampled_check(loop, cont, states=rotor_states(full, rotor)
                              if full_model else None,
                              advice=_advice(cfg, full, sampled=True,
                                             delay=getattr(ev.design, "delay", None))
                              if full_model and cfg.rotor is not None else None)
        check = replace(check, detail=f"{check.detail} (on the {on}, "
                                      f"{d.method}, {d.delay_samples} sample"
                                      f"{'s' if d.delay_samples != 1 else ''} of delay)")
        out[kind] = replace(ev, checks=ev.checks + (check,))
    # the rate against the modes of the full model (the design plant without one)
    modelled = full if full is not None else plant
    nyq = nyquist_check(d.rate_hz, poles=np.linalg.eigvals(modelled.A))
    return out, dict(discrete=discrete, sampled=sampled, sampled_on=where, nyquist=nyq)
