"""A saved design as the design source: what ``ambctl check`` signs off without redesigning.

An earlier ``ambctl design`` (or ``simulate``) run left its out dir: ``design.json`` and
``gains.npz`` (or ``gains.mat``) with each controller's continuous matrices
(``<type>_A`` .. ``_D`` of an output feedback, ``G_<type>`` of a state feedback, with
their signal names and units) and, with ``discretise:``, the discrete algorithm the DSP
runs (``<type>_Ad`` .. ``_Dd``, ``<type>_dt``; its method, delay and prewarp frequency
are in ``design.json``'s ``discrete`` block). ``read_saved`` reads that folder into
``SavedRun``; ``ambctl.run(cfg, until="analyse", saved=saved)`` then runs the pipeline
with the design stage taking its controllers from it (``evaluations``) instead of
designing them:

    model -> reduce -> check -> design (source: saved) -> discretise -> analyse -> simulate

Naming, so that the two "checks" are not confused: the pipeline *stage* ``check`` is the
design-input check (what ``ambctl validate`` runs, and what ``ambctl check`` runs too on
the way); the *command* ``ambctl check`` runs to the ``analyse`` stage with the design
source "saved" (``pipeline.COMMANDS["check"]``, ``pipeline.SAVED_COMMANDS``) and writes
``check.json`` instead of ``design.json``.

- Signals. Each saved controller must fit the config's plant by name and unit: an output
  feedback reads ``e_<sensor output>`` [V] and commands the plant's inputs (coil
  currents [A]); a state-feedback gain multiplies the plant's states, so it applies only
  to a design plant with the same states (names, count and units: the same reduction);
  anything else is bad input (``SavedDesignError``, exit 2) naming the gains file and
  what differs. Modal and balanced coordinates have no unit: their names can match
  while the coordinates are those of the changed model; a warning says so.
- Discrete. When the saved run has discrete controllers, those are what the DSP runs:
  they are used as saved, at their own rate, method and delay; the config's
  ``discretise:`` is replaced by theirs (``effective_config``) and a warning says so
  when it differed or was missing. Without saved discrete controllers, the continuous
  ones are discretised at the config's ``discretise:``.

Reading is file I/O, done once before the run (the stages do none).
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import Problem, SavedDesignError
from .types import Check, Controller, Evaluation

#: where ``ambctl check`` writes by default: beside the saved design's folder, never in it
CHECK_SUFFIX = "-check"


@dataclass(frozen=True)
class SavedDesign:
    """The design record of a controller read from a saved run (``Controller.design``).

    Parameters
    ----------
    folder : str
        The saved run's out dir.
    gains_file : str
        The file the matrices were read from (``gains.npz`` or ``gains.mat``).
    kind : str
        The controller type.
    """

    folder: str
    gains_file: str
    kind: str


@dataclass(frozen=True)
class SavedController:
    """One saved controller.

    Parameters
    ----------
    controller : Controller
        The continuous controller (names and units from the gains file).
    discrete : DiscreteController or None
        The saved discrete algorithm (None when the run had no ``discretise:``).
    """

    controller: Controller
    discrete: object = None


@dataclass(frozen=True)
class SavedRun:
    """A saved design folder, read.

    Parameters
    ----------
    folder : str
        The folder.
    design_file : str
        Its ``design.json``.
    gains_file : str
        Its gains file (``gains.npz``, else ``gains.mat``).
    main : str
        The saved run's main controller type.
    controllers : dict of str to SavedController
        Every saved controller, by type (the main one first).
    sha256 : dict of str to str
        SHA-256 of ``design.json`` and of the gains file (provenance in check.json).
    config : str or None
        The config the saved run was made from (as its design.json says).
    name : str or None
        Its ``name``.
    """

    folder: str
    design_file: str
    gains_file: str
    main: str
    controllers: dict = field(default_factory=dict)
    sha256: dict = field(default_factory=dict)
    config: str | None = None
    name: str | None = None

    @property
    def discretise(self) -> dict | None:
        """The saved discrete controllers' rate_hz, method, prewarp_hz and
        delay_samples (None when none was saved)."""
        for sc in self.controllers.values():
            if sc.discrete is not None:
                return _discrete_options(sc.discrete)
        return None


def _discrete_options(Kd) -> dict:
    return {"rate_hz": Kd.rate_hz, "method": Kd.method, "prewarp_hz": Kd.prewarp_hz,
            "delay_samples": Kd.delay_samples}


def _error(source, path: str, message: str) -> SavedDesignError:
    return SavedDesignError(str(source), [Problem(path, message)])


def _strings(value) -> tuple[str, ...]:
    """Names or units as saved: a string array (.npz) or a cell array (.mat)."""
    arr = np.asarray(value, dtype=object).ravel()
    out = []
    for item in arr:
        while isinstance(item, np.ndarray):
            item = item.ravel()[0] if item.size else ""
        out.append(str(item).strip())
    return tuple(out)


def _read_arrays(path: Path) -> dict:
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                return {k: z[k] for k in z.files}
        from scipy.io import loadmat

        return {k: v for k, v in loadmat(path).items() if not k.startswith("__")}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile,
            NotImplementedError) as exc:
        raise _error(path, "", f"cannot read the saved gains: {type(exc).__name__}: "
                               f"{exc}") from None


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _matrix(arrays: dict, key: str, source: Path) -> np.ndarray:
    if key not in arrays:
        raise _error(source, key, f"missing (the file holds: {', '.join(sorted(arrays))})")
    a = np.asarray(arrays[key])
    if a.dtype.kind not in "fiu" or not np.all(np.isfinite(a)):
        raise _error(source, key, f"expected a finite real array, got dtype {a.dtype}")
    return np.atleast_2d(a.astype(float)) if a.ndim else a.astype(float)


def _names(arrays: dict, key: str, source: Path) -> tuple[str, ...]:
    if key not in arrays:
        raise _error(source, key, f"missing (the file holds: {', '.join(sorted(arrays))})")
    return _strings(arrays[key])


def _read_controller(kind: str, arrays: dict, gains: Path, folder: Path,
                     discrete_block: dict | None, design_file: Path,
                     where: str) -> SavedController:
    from .design.registry import OUTPUT_FEEDBACK, get
    from .discretise.realise import DiscreteController

    record = SavedDesign(folder=str(folder), gains_file=str(gains), kind=kind)
    try:
        if get(kind).family == OUTPUT_FEEDBACK:
            A, B, C, D = (_matrix(arrays, f"{kind}_{k}", gains) for k in "ABCD")
            if A.size == 0:
                A = np.zeros((0, 0))
            K = Controller(kind=kind, A=A, B=B, C=C, D=D,
                           inputs=_names(arrays, f"{kind}_inputs", gains),
                           outputs=_names(arrays, f"{kind}_outputs", gains),
                           input_units=_names(arrays, f"{kind}_input_units", gains),
                           output_units=_names(arrays, f"{kind}_output_units", gains),
                           design=record)
        else:
            G = _matrix(arrays, f"G_{kind}", gains)
            states = _names(arrays, f"states_{kind}", gains)
            units = _names(arrays, f"state_units_{kind}", gains)
            outputs = _names(arrays, f"outputs_{kind}", gains)
            out_units = _names(arrays, f"output_units_{kind}", gains)
            if G.shape != (len(outputs), len(states)) or len(units) != len(states):
                raise _error(gains, f"G_{kind}", f"expected a {len(outputs)}x"
                             f"{len(states)} gain (outputs_{kind} x states_{kind}), "
                             f"got {G.shape[0]}x{G.shape[1]}")
            K = _state_feedback(kind, G, states, units, outputs, out_units, record, gains)
    except ValueError as exc:
        if isinstance(exc, SavedDesignError):
            raise
        raise _error(gains, kind, f"the matrices do not fit together: {exc}") from None
    if f"{kind}_Ad" not in arrays:
        return SavedController(K)
    Ad, Bd, Cd, Dd = (_matrix(arrays, f"{kind}_{k}d", gains) for k in "ABCD")
    if Ad.size == 0:
        Ad = np.zeros((0, 0))
    dt = float(np.ravel(_matrix(arrays, f"{kind}_dt", gains))[0])
    if not dt > 0:
        raise _error(gains, f"{kind}_dt", f"expected a positive sample time [s], got {dt}")
    if not isinstance(discrete_block, dict):
        raise _error(design_file, f"{where}discrete", "missing: the gains file has the "
                     f"discrete {kind} controller, but design.json does not say its "
                     "method and delay")
    method = discrete_block.get("method")
    delay = discrete_block.get("delay_samples")
    prewarp = discrete_block.get("prewarp_hz")
    if method not in ("tustin", "zoh", "matched"):
        raise _error(design_file, f"{where}discrete.method",
                     f"expected tustin, zoh or matched, got {method!r}")
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise _error(design_file, f"{where}discrete.delay_samples",
                     f"expected an integer >= 0 [samples], got {delay!r}")
    if prewarp is not None and not (isinstance(prewarp, (int, float)) and prewarp > 0):
        raise _error(design_file, f"{where}discrete.prewarp_hz",
                     f"expected a positive frequency [Hz] or null, got {prewarp!r}")
    try:
        m, p = K.D.shape
        nk = Ad.shape[0]
        shapes = {"Ad": (nk, nk), "Bd": (nk, p), "Cd": (m, nk), "Dd": (m, p)}
        for key, arr in zip(shapes, (Ad, Bd, Cd, Dd)):
            if arr.size == 0 and 0 in shapes[key]:
                continue
            if arr.shape != shapes[key]:
                raise _error(gains, f"{kind}_{key}", f"expected shape {shapes[key]} "
                             f"(the controller has {p} inputs and {m} outputs), got "
                             f"{arr.shape}")
        Kd = DiscreteController(
            A=Ad.reshape(nk, nk), B=Bd.reshape(nk, p), C=Cd.reshape(m, nk),
            D=Dd.reshape(m, p), dt=dt, method=method,
            prewarp_hz=None if prewarp is None else float(prewarp), delay_samples=delay,
            inputs=K.inputs, outputs=K.outputs, input_units=K.input_units,
            output_units=K.output_units, continuous_A=K.A, continuous_B=K.B,
            continuous_C=K.C, continuous_D=K.D,
            notes=tuple(str(n) for n in discrete_block.get("notes") or ()))
    except ValueError as exc:
        if isinstance(exc, SavedDesignError):
            raise
        raise _error(gains, f"{kind}_Ad", f"the discrete matrices do not fit: {exc}"
                     ) from None
    return SavedController(K, Kd)


def _state_feedback(kind, G, states, units, outputs, out_units, record, gains):
    """The ``Controller`` of a saved gain, as ``design.lqr`` builds it."""
    from .design.registry import get

    m = G.shape[0]
    if get(kind).force_state:            # lqr_rate: columns are the m forces, then x
        if len(states) < m:
            raise _error(gains, f"states_{kind}", f"expected the {m} forces and then the "
                         f"plant states, got {len(states)} names")
        n = len(states) - m
        return Controller(kind=kind, A=-G[:, :m], B=-G[:, m:], C=np.eye(m),
                          D=np.zeros((m, n)), inputs=states[m:], outputs=states[:m],
                          input_units=units[m:], output_units=units[:m],
                          states=states[:m], design=record)
    n = len(states)
    return Controller(kind=kind, A=np.zeros((0, 0)), B=np.zeros((0, n)),
                      C=np.zeros((m, 0)), D=-G, inputs=states, outputs=outputs,
                      input_units=units, output_units=out_units, design=record)


def read_saved(folder) -> SavedRun:
    """Read the controllers of a saved run folder.

    Parameters
    ----------
    folder : str or Path
        The out dir of an earlier ``ambctl design`` (or ``simulate``) run that passed:
        ``design.json`` and ``gains.npz`` (else ``gains.mat``).

    Returns
    -------
    SavedRun
        Every saved controller (continuous, and discrete when the run had
        ``discretise:``), with names and units.

    Raises
    ------
    SavedDesignError
        A missing folder or file, a run that failed (it has no gains), a corrupt or
        incomplete file: naming the file and the entry.
    """
    from .design.registry import TYPES

    folder = Path(folder)
    if not folder.is_dir():
        raise _error(folder, "--design", "no such folder: give the out dir of an earlier "
                     "'ambctl design' run (design.json, gains.npz)")
    design_file = folder / "design.json"
    if not design_file.is_file():
        raise _error(design_file, "", "missing: the folder holds no saved design "
                     "(run 'ambctl design' into it first)")
    try:
        d = json.loads(design_file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise _error(design_file, "", f"cannot read it as JSON: {exc}") from None
    if not isinstance(d, dict):
        raise _error(design_file, "", "expected a JSON object")
    if d.get("status") != "ok":
        raise _error(design_file, "status", f"the saved run did not pass "
                     f"(status {d.get('status')!r}): it has no gains to check; failures: "
                     + "; ".join(map(str, d.get("failures") or ())))
    main = (d.get("controller") or {}).get("type") if isinstance(d.get("controller"),
                                                                  dict) else None
    if main not in TYPES:
        raise _error(design_file, "controller.type", f"expected one of "
                     f"{', '.join(TYPES)}, got {main!r}")
    compare = d.get("compare") or {}
    if not isinstance(compare, dict):
        raise _error(design_file, "compare", "expected an object")
    gains = folder / "gains.npz"
    if not gains.is_file():
        gains = folder / "gains.mat"
    if not gains.is_file():
        raise _error(folder / "gains.npz", "", "missing (nor gains.mat): the saved run's "
                     "controller matrices are needed")
    arrays = _read_arrays(gains)
    controllers = {main: _read_controller(main, arrays, gains, folder, d.get("discrete"),
                                          design_file, "")}
    for kind, block in compare.items():
        if kind not in TYPES or not isinstance(block, dict) or block.get("error"):
            continue
        controllers[kind] = _read_controller(kind, arrays, gains, folder,
                                             block.get("discrete"), design_file,
                                             f"compare.{kind}.")
    return SavedRun(folder=str(folder), design_file=str(design_file),
                    gains_file=str(gains), main=main, controllers=controllers,
                    sha256={design_file.name: _digest(design_file),
                            gains.name: _digest(gains)},
                    config=d.get("config"), name=d.get("name"))


def _fmt(names, units) -> str:
    return "[" + ", ".join(f"{n} [{u}]" if u else n for n, u in zip(names, units)) + "]"


def _differs(what: str, found, found_units, expected, expected_units, role: str) -> str:
    return (f"{what}: the saved controller has {len(found)} "
            f"{_fmt(found, found_units)}; the config's plant has {len(expected)} "
            f"{role} {_fmt(expected, expected_units)}")


def _short(names, limit: int = 8) -> tuple:
    return tuple(names) if len(names) <= limit else tuple(names[:limit]) + ("...",)


def match_problems(saved: SavedRun, cfg, plant) -> list[Problem]:
    """How the saved controllers do not fit the config's plant (empty: they fit).

    Parameters
    ----------
    saved : SavedRun
        The saved run.
    cfg : Config
        The config (``controller.type`` and ``compare``).
    plant : Plant
        The design plant of the config (reduced, for a reduced rotor).

    Returns
    -------
    list of Problem
        Each at the gains file's entry (``hinf_inputs``, ``states_lqr``, ...), saying
        what the saved controller has and what the plant has.
    """
    from .design.registry import OUTPUT_FEEDBACK, get

    problems = []
    for kind in used_kinds(saved, cfg):
        K = saved.controllers[kind].controller
        if get(kind).family == OUTPUT_FEEDBACK:
            if plant.Cy is None:
                problems.append(Problem(f"{kind}_inputs", "an output-feedback controller "
                                        "needs sensors; the config's plant has none"))
                continue
            want = tuple(f"e_{y}" for y in plant.outputs)
            if (K.inputs, K.input_units) != (want, plant.output_units):
                problems.append(Problem(f"{kind}_inputs", _differs(
                    "inputs (sensor errors)", K.inputs, K.input_units, want,
                    plant.output_units, "sensor errors")))
            if (K.outputs, K.output_units) != (plant.inputs, plant.input_units):
                problems.append(Problem(f"{kind}_outputs", _differs(
                    "outputs", K.outputs, K.output_units, plant.inputs,
                    plant.input_units, "inputs")))
            continue
        key = f"states_{kind}"
        if (K.inputs, K.input_units) != (plant.states, plant.state_units):
            problems.append(Problem(key, (
                f"a state-feedback gain applies only to a plant with the same states "
                f"(names, count, units: the same reduction): the saved gain multiplies "
                f"{len(K.inputs)} states {_fmt(_short(K.inputs), K.input_units)}, the "
                f"config's design plant has {plant.n_states} "
                f"{_fmt(_short(plant.states), plant.state_units)}")))
        if (K.outputs, K.output_units) != (plant.inputs, plant.input_units):
            problems.append(Problem(f"outputs_{kind}", _differs(
                "commands", K.outputs, K.output_units, plant.inputs, plant.input_units,
                "inputs")))
    return problems


def used_kinds(saved: SavedRun, cfg) -> tuple[str, ...]:
    """The controller types checked: the config's that the saved run holds.

    Parameters
    ----------
    saved : SavedRun
        The saved run.
    cfg : Config
        The config (``controller.type``, ``controller.compare``).

    Returns
    -------
    tuple of str
        ``controller.type`` first, then the compared types, those saved only.
    """
    return tuple(k for k in cfg.kinds if k in saved.controllers)


def kind_problems(saved: SavedRun, cfg) -> list[Problem]:
    """Whether the config's main controller type is in the saved run.

    Parameters
    ----------
    saved : SavedRun
        The saved run.
    cfg : Config
        The config (``controller.type``).

    Returns
    -------
    list of Problem
        Empty when it is; else one, at ``controller.type``, listing the saved types.
    """
    main = cfg.controller.type
    if main in saved.controllers:
        return []
    return [Problem("controller.type", f"the saved run holds no {main} controller "
                    f"(it holds {', '.join(saved.controllers)}): set controller.type to "
                    "one of them")]


def _describe(d: dict) -> str:
    return (f"{d['rate_hz']:g} Hz, {d['method']}"
            + (f" prewarped at {d['prewarp_hz']:g} Hz" if d.get("prewarp_hz") else "")
            + f", {d['delay_samples']} sample{'s' if d['delay_samples'] != 1 else ''} "
              "of delay")


def effective_config(cfg, saved: SavedRun):
    """The config whose ``discretise:`` is that of the saved discrete controllers.

    Parameters
    ----------
    cfg : Config
        The validated config.
    saved : SavedRun
        The saved run.

    Returns
    -------
    tuple of (Config, tuple of str)
        The config to run (its ``discretise:`` replaced by the saved controllers' rate,
        method, prewarp and delay when they were saved discrete; unchanged otherwise),
        and the warnings: the config's other ``discretise:``, missing or different, or
        unused controller types.
    """
    from .config.sections import DiscretiseSection

    warnings = []
    unused = [k for k in cfg.kinds if k not in saved.controllers]
    if unused:
        warnings.append(f"controller.compare: {', '.join(unused)} not in the saved design "
                        f"({saved.folder}): not checked")
    kinds = used_kinds(saved, cfg)
    sd = next((_discrete_options(saved.controllers[k].discrete) for k in kinds
               if saved.controllers[k].discrete is not None), None)
    if sd is None:
        if cfg.discretise is not None:
            warnings.append("the saved design has no discrete controllers: the saved "
                            "continuous ones are discretised at the config's discretise: "
                            f"({_describe(cfg.discretise.model_dump())})")
        return cfg, tuple(warnings)
    others = {_describe(_discrete_options(sc.discrete))
              for k, sc in saved.controllers.items() if k in kinds and sc.discrete}
    if len(others) > 1:
        raise _error(saved.gains_file, "", "the saved discrete controllers differ in rate, "
                     f"method or delay ({'; '.join(sorted(others))}): check them one at a "
                     "time (controller.type, controller.compare: [])")
    d = cfg.discretise
    rate = sd["rate_hz"]
    if d is not None and abs(d.rate_hz - rate) <= 1e-9 * rate:
        rate = d.rate_hz                        # as configured (8000, not 7999.99...)
    # how the design modelled the delay is the design's, not the discrete controller's
    design_keys = ({} if d is None else {"design_for_delay": d.design_for_delay,
                                         "delay_pade_order": d.delay_pade_order})
    new = DiscretiseSection(rate_hz=rate, method=sd["method"], prewarp_hz=sd["prewarp_hz"],
                            delay_samples=sd["delay_samples"], **design_keys)
    used = f"the saved discrete controllers are used, as the DSP runs them ({_describe(sd)})"
    if d is None:
        warnings.append(f"discretise: not in the config; {used}")
    elif new.model_dump() != d.model_dump():
        warnings.append(f"discretise: the config's ({_describe(d.model_dump())}) differs "
                        f"from the saved design's; {used}, not the config's")
    return cfg.model_copy(update={"discretise": new}), tuple(warnings)


def state_warnings(saved: SavedRun, cfg, plant) -> tuple[str, ...]:
    """Warnings for state feedback on a rotor's coordinates without a unit.

    Modal and balanced states have no physical unit: their names match the saved gain's,
    but they are the coordinates of the config's model, which differ from the saved
    run's when the model changed.

    Parameters
    ----------
    saved : SavedRun
        The saved run.
    cfg : Config
        The config (a rotor's; explicit matrices name their own states).
    plant : Plant
        The design plant.

    Returns
    -------
    tuple of str
        One warning per such state-feedback controller.
    """
    from .design.registry import STATE_FEEDBACK, get

    out = []
    if cfg.rotor is None:       # explicit matrices: the states are what the config names
        return ()
    for kind in used_kinds(saved, cfg):
        if get(kind).family == STATE_FEEDBACK and plant.n_states and not all(
                plant.state_units):
            out.append(f"{kind}: the design plant's states have no physical unit (modal or "
                       "balanced coordinates): the saved gain acts on the config's model's "
                       "coordinates of the same names, which differ from the saved run's "
                       "if the model changed")
    return tuple(out)


def evaluations(cfg, saved: SavedRun, plant, full, projection, rotor, *, weights=None,
                x0=None, u0=None) -> dict:
    """The design stage with the design source "saved": each saved controller closed on
    the design plant and checked there and on the full model, as a designed one.

    Parameters
    ----------
    cfg : Config
        The config (its plant already matched by ``match_problems``).
    saved : SavedRun
        The saved run.
    plant : Plant
        The design plant.
    full : Plant or None
        The full rotor model.
    projection : ndarray or None
        x_r = P x (state feedback on a reduced rotor).
    rotor : RotorModel or None
        The FE model.
    weights : Weights, optional
        The config's cost weights: with them and ``x0``, a state feedback gets its
        eq.-(7) cost on the design plant (``cost.with_cost``).
    x0, u0 : ndarray, optional
        The initial plant state and force.

    Returns
    -------
    dict of str to Evaluation
        By controller type, the main one first; checks ``closed_loop_stable`` and, on a
        rotor, ``full_model_stable`` (and ``cost_finite`` with a cost).
    """
    from .cost import full_model_check, with_cost
    from .design.registry import STATE_FEEDBACK, get
    from .linalg import is_stable, stability_margin
    from .loop import close

    out = {}
    for kind in used_kinds(saved, cfg):
        K = saved.controllers[kind].controller
        loop = close(K, plant)
        poles = loop.poles
        checks = (Check("closed_loop_stable", bool(is_stable(poles)),
                        f"the saved controller on the design plant: largest closed-loop "
                        f"real part {stability_margin(poles):.6g} 1/s (must be < 0)"),)
        if rotor is not None and full is not None:
            if get(kind).family == STATE_FEEDBACK:
                if projection is not None:
                    checks += (full_model_check(K, full, projection, rotor=rotor),)
            elif full.Cy is not None:
                checks += (full_model_check(K, full, rotor=rotor),)
        ev = Evaluation(controller=K, loop=loop, cost=None, checks=checks)
        if get(kind).family == STATE_FEEDBACK and weights is not None and x0 is not None:
            ev = with_cost(ev, weights, x0, u0)
        out[kind] = ev
    return out


def default_out(design_dir) -> Path:
    """Where ``ambctl check`` writes by default: ``<design dir>-check`` beside it.

    Parameters
    ----------
    design_dir : str or Path
        The saved design's folder.

    Returns
    -------
    Path
    """
    p = Path(design_dir)
    if p.name in ("", ".", ".."):
        p = p.resolve()
    return p.with_name(p.name + CHECK_SUFFIX)

