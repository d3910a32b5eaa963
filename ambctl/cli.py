"""The ``ambctl`` command: a thin typer layer over the library (no numerics here).

Exit codes: 0 success; 1 a design or check failed; 2 bad input (the problems are printed
with their field paths, without a traceback unless ``--debug``).

Heavy modules (python-control, matplotlib, the pipeline) are imported inside the
commands, so ``ambctl --help`` stays fast.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    help="Design and simulate controllers for rotors on active magnetic bearings.\n\n"
         "Pipeline: validate -> model -> design -> simulate. Each command takes a YAML "
         "config and runs the stages it needs; check signs off a saved design on the "
         "config's model without redesigning it; sweep runs the design over a grid of "
         "config values.")

# help texts are rich markup: a literal "[" is written "\\[" (else "[default: ...]" is
# taken for a style and vanishes); flags get an empty metavar (no "<bool>")
ConfigArg = Annotated[Path, typer.Argument(help="The YAML config file.", show_default=False)]
OutOpt = Annotated[Optional[Path], typer.Option(
    "--out", "-o", help="Output folder (default: output.dir of the config, else "
                        "out/<config file name>).", show_default=False, metavar="DIR")]
SetOpt = Annotated[Optional[list[str]], typer.Option(
    "--set", help="Override a config key, e.g. --set controller.type=pid or --set "
                  "rotor.bearings[0].bias.current=0.5 (repeatable; the value is read as "
                  "YAML, never evaluated).", show_default=False, metavar="KEY=VALUE")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print a JSON summary on stdout.",
                                       metavar="")]
DebugOpt = Annotated[bool, typer.Option("--debug", help="Show tracebacks of errors.",
                                        metavar="")]

EXIT_FAILED, EXIT_BAD_INPUT = 1, 2

#: ``--blas-threads``: the BLAS thread limit the computing commands run under (set by the
#: app's callback before a command runs; 0 leaves OpenBLAS's own setting)
_BLAS = {"threads": 1}


@app.callback()
def _options(blas_threads: Annotated[int, typer.Option(
        "--blas-threads", min=0, envvar="AMBCTL_BLAS_THREADS", show_envvar=True,
        metavar="N",
        help="BLAS (OpenBLAS) threads while a command computes; 0 leaves the library's "
             "own setting (one per core, or OPENBLAS_NUM_THREADS). ambctl's matrices "
             "are small, where more threads cost CPU and time.")] = 1) -> None:
    """Design and simulate controllers for rotors on active magnetic bearings."""
    _BLAS["threads"] = blas_threads


def _blas_limit():
    """The ``--blas-threads`` limit, entered only by a command that computes (so that
    ``--help`` loads no BLAS)."""
    from .blas import limit_blas_threads

    return limit_blas_threads(_BLAS["threads"])


def _emit(summary: dict, as_json: bool, text: str = "", *, err: bool = False) -> None:
    """Print the run's summary: one JSON object on stdout with --json (the human text
    then goes to stderr), else the text on stdout (or stderr)."""
    if as_json:
        typer.echo(json.dumps(summary, indent=2, allow_nan=True))
        if text:
            typer.echo(text, err=True)
    elif text:
        typer.echo(text, err=err)


def _fail(exc: BaseException, debug: bool, as_json: bool = False) -> None:
    """Bad input (ConfigError, ModelError, OutDirError): exit 2, nothing written."""
    from .errors import ConfigError

    if debug:
        raise exc
    if isinstance(exc, ConfigError):
        problems = [{"path": p.path, "message": p.message} for p in exc.problems]
        source, text = exc.source, str(exc)
    else:
        from .errors import OutDirError

        path = "--out" if isinstance(exc, OutDirError) else getattr(exc, "path", "")
        problems = [{"path": path, "message": str(exc)}]
        source, text = None, f"error: {exc}"
    _emit({"status": "bad_input", "source": source, "problems": problems}, as_json, text,
          err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _load(config: Path, overrides, debug: bool, as_json: bool = False):
    from . import config as cfgmod
    from .errors import AmbctlError

    try:
        return cfgmod.load(config, overrides or ())
    except AmbctlError as exc:
        _fail(exc, debug, as_json)


def _out_dir(config: Path, cfg, out: Path | None) -> Path:
    if out is not None:
        return out
    if cfg.output.dir:
        return Path(cfg.output.dir)
    return Path("out") / config.stem


EXIT_INTERRUPTED = 130


#: what each section a command requires holds, for the "missing" message
_REQUIRED = {"controller": "its type; and weights:, unless the plant is given as "
                           "plant.generalized",
             "simulate": "initial, t_end [s], dt [s]; or scenarios",
             "rotor": "a rotor to analyse"}


class _Progress:
    """The simulation's progress on stderr, once it has run for a second: a bar on a
    terminal (rich), plain lines otherwise (CI logs); and the design stage's steps
    (``stage``): one line rewritten in place on a terminal, plain lines otherwise."""

    DELAY = 1.0

    def __init__(self) -> None:
        import time

        self._clock = time.monotonic
        self._start = self._clock()
        self._bar = None
        self._task = None
        self._tty = sys.stderr.isatty()

    def __call__(self, done: int, total: int, label: str) -> None:
        if self._clock() - self._start < self.DELAY:
            return
        if not self._tty:
            typer.echo(f"simulate: {done}/{total} {label}", err=True)
            return
        if self._bar is None:
            if getattr(self, "_line", False):          # a design step's line: clear it
                sys.stderr.write("\r" + " " * 79 + "\r")
                self._line = False
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, \
                TextColumn, TimeRemainingColumn

            self._bar = Progress(TextColumn("simulate"), BarColumn(), MofNCompleteColumn(),
                                 TimeRemainingColumn(), TextColumn("{task.description}"),
                                 console=Console(stderr=True), transient=True)
            self._bar.start()
            self._task = self._bar.add_task("", total=total)
        self._bar.update(self._task, completed=done, description=label)
        if done >= total:
            self.close()

    def stage(self, label: str) -> None:
        """A step of a long stage (``design hinf: γ step 3: 1.2345 feasible``)."""
        if self._clock() - self._start < self.DELAY:
            return
        if not self._tty:
            typer.echo(label, err=True)
            return
        width = 79
        sys.stderr.write("\r" + label[:width].ljust(width))
        sys.stderr.flush()
        self._line = True

    def close(self) -> None:
        if getattr(self, "_line", False):
            sys.stderr.write("\r" + " " * 79 + "\r")
            sys.stderr.flush()
            self._line = False
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


def _run_stage(config: Path, out: Path | None, overrides, as_json: bool, debug: bool,
               command: str, design_dir: Path | None = None,
               simulate: bool = False) -> None:
    """Run the pipeline to a stage and write its files; Ctrl-C is exit 130, with the
    JSON summary too (an interrupted write is cleaned up by the next run)."""
    try:
        with _blas_limit():
            _run_stage_body(config, out, overrides, as_json, debug, command, design_dir,
                            simulate)
    except KeyboardInterrupt:
        if debug:
            raise
        _emit({"status": "interrupted", "failures": ["interrupted (SIGINT)"]}, as_json,
              "interrupted: the out dir is left as it was, or, if the files were being "
              "written, without its manifest (the next run into it cleans up)", err=True)
        raise typer.Exit(EXIT_INTERRUPTED) from None


def _saved_target(config: Path, cfg, design_dir: Path | None, out: Path | None):
    """``ambctl check``: the saved design's folder and the out dir (by default beside
    it, ``<design dir>-check``; never the saved folder itself)."""
    from .errors import OutDirError
    from .saved import default_out

    source = design_dir if design_dir is not None else _out_dir(config, cfg, None)
    target = out if out is not None else default_out(source)
    if target.resolve() == source.resolve():
        raise OutDirError(f"--out {target}: is the saved design's folder; the check "
                          "would replace its files: give another folder")
    return source, target


def _run_stage_body(config: Path, out: Path | None, overrides, as_json: bool, debug: bool,
                    command: str, design_dir: Path | None = None,
                    simulate: bool = False) -> None:
    from .errors import ConfigError, ModelError, OutDirError, Problem
    from .outdir import check_usable

    from .pipeline import COMMANDS, SAVED_COMMANDS

    cfg = _load(config, overrides, debug, as_json)
    until, required = COMMANDS[command]
    if simulate:                           # ambctl check --simulate
        until, required = "simulate", required + ("simulate",)
    missing = [Problem(section, f"required by 'ambctl {command}' ({_REQUIRED[section]}), "
                                "but missing")
               for section in required if getattr(cfg, section) is None]
    if missing:
        _fail(ConfigError(str(config), missing), debug, as_json)
    saved = source_dir = None
    try:
        if command in SAVED_COMMANDS:
            source_dir, target = _saved_target(config, cfg, design_dir, out)
        else:
            target = _out_dir(config, cfg, out)
        check_usable(target)
        if command in SAVED_COMMANDS:
            from .saved import read_saved

            saved = read_saved(source_dir)
    except (ConfigError, OutDirError) as exc:
        _fail(exc, debug, as_json)
    from . import report
    from .outdir import write_run
    from .pipeline import run

    progress = _Progress()
    try:
        result = run(cfg, until=until, progress=progress, saved=saved)
        files = report.output_files(result, source=str(config), plots=cfg.output.plots)
    except (ConfigError, ModelError) as exc:
        _fail(exc, debug, as_json)
    except Exception as exc:  # noqa: BLE001 - a failure after validation is still reported
        if debug:
            raise
        failure = f"internal error in 'ambctl {command}': {type(exc).__name__}: {exc}"
        files = report.failure_files(cfg, source=str(config), failure=failure,
                                     design=command in ("design", "simulate", "check"),
                                     file="check.json" if saved else "design.json")
        _write_and_exit_failed(target, files, config, command, [failure], as_json, debug)
    finally:
        progress.close()
    status = "ok" if result.passed else "failed"
    saved_from = {} if saved is None else {"design": str(source_dir)}
    try:
        written = write_run(target, files, manifest={
            "status": status, "failures": result.failures, "command": command,
            "config": str(config), **saved_from, **report.version_stamp()})
    except OutDirError as exc:
        _fail(exc, debug, as_json)
    summary = {"status": status, "failures": result.failures,
               "out": str(target), "files": [p.name for p in written],
               **report.stage_summaries(result, source=str(config))}
    text = report.text_summary(result) + f"\nwrote {len(written)} files to {target}/"
    _emit(summary, as_json, text)
    if not result.passed:
        typer.echo("FAILED:\n  " + "\n  ".join(result.failures), err=True)
        raise typer.Exit(EXIT_FAILED)


def _write_and_exit_failed(target, files, config, command, failures, as_json, debug):
    from . import report
    from .errors import OutDirError
    from .outdir import write_run

    try:
        written = write_run(target, files, manifest={
            "status": "failed", "failures": failures, "command": command,
            "config": str(config), **report.version_stamp()})
    except OutDirError as exc:
        _fail(exc, debug, as_json)
    _emit({"status": "failed", "failures": failures, "out": str(target),
           "files": [p.name for p in written]}, as_json)
    typer.echo("FAILED:\n  " + "\n  ".join(failures), err=True)
    raise typer.Exit(EXIT_FAILED)


@app.command()
def validate(config: ConfigArg, set_: SetOpt = None, as_json: JsonOpt = False,
             debug: DebugOpt = False) -> None:
    """Check a config; print every problem with its field path (exit 2 if any).

    Builds the model and the reduced plant and checks the design inputs (weights,
    stabilisability, initial state) on them, without designing.
    """
    from . import report
    from .errors import AmbctlError
    from .pipeline import COMMANDS, run

    cfg = _load(config, set_, debug, as_json)
    try:
        with _blas_limit():
            result = run(cfg, until=COMMANDS["validate"][0])
    except AmbctlError as exc:
        _fail(exc, debug, as_json)
    _emit(report.validation_summary(result, source=str(config)), as_json,
          report.validation_text(result, source=str(config)))


@app.command()
def model(config: ConfigArg, out: OutOpt = None, set_: SetOpt = None,
          as_json: JsonOpt = False, debug: DebugOpt = False) -> None:
    """Build the rotor model: modes, Campbell diagram, mode shapes, reduction error."""
    _run_stage(config, out, set_, as_json, debug, "model")


@app.command()
def design(config: ConfigArg, out: OutOpt = None, set_: SetOpt = None,
           as_json: JsonOpt = False, debug: DebugOpt = False) -> None:
    """Design the controllers; write design.json and the gains (.npz, .mat)."""
    _run_stage(config, out, set_, as_json, debug, "design")


@app.command()
def simulate(config: ConfigArg, out: OutOpt = None, set_: SetOpt = None,
             as_json: JsonOpt = False, debug: DebugOpt = False) -> None:
    """Design, then simulate each controller; write responses (CSV), costs.json, plots."""
    _run_stage(config, out, set_, as_json, debug, "simulate")


DesignOpt = Annotated[Optional[Path], typer.Option(
    "--design", help="The saved design's folder: the out dir of an earlier 'ambctl "
                     "design' run (design.json, gains.npz) (default: output.dir of the "
                     "config, else out/<config file name>).", show_default=False,
    metavar="DIR")]
CheckOutOpt = Annotated[Optional[Path], typer.Option(
    "--out", "-o", help="Output folder for check.json and the sign-off plots (default: "
                        "<design folder>-check beside it; never the design folder).",
    show_default=False, metavar="DIR")]


SimulateOpt = Annotated[bool, typer.Option(
    "--simulate", help="Also run simulate: (its scenarios) with the saved controllers.",
    metavar="")]


@app.command()
def check(config: ConfigArg, design_dir: DesignOpt = None, out: CheckOutOpt = None,
          set_: SetOpt = None, simulate_: SimulateOpt = False, as_json: JsonOpt = False,
          debug: DebugOpt = False) -> None:
    """Sign off a saved design on this config's model, without redesigning.

    Reads the controllers of an earlier run's folder (and the discrete
    ones the DSP runs), closes them on the config's model and writes
    check.json: the sampled loop, the sign-off figures, the checks: gates.
    Exit 1 if one fails; 2 for a missing or corrupt folder, or signals
    that do not match the plant.
    """
    _run_stage(config, out, set_, as_json, debug, "check", design_dir, simulate_)


class _SweepProgress:
    """A sweep's progress on stderr: a bar with the points done, the failures and the
    ETA on a terminal (rich), plain lines otherwise (CI logs: about every 5 % of the
    points, or every 10 s)."""

    def __init__(self, quiet: bool = False) -> None:
        import time

        self._clock = time.monotonic
        self._last = self._clock()
        self._bar = self._task = None
        self._tty = sys.stderr.isatty() and not quiet
        self._quiet = quiet
        self.failed = 0

    def __call__(self, record: dict, done: int, total: int) -> None:
        self.failed += record["status"] != "ok"
        if self._tty:
            if self._bar is None:
                from rich.console import Console
                from rich.progress import (BarColumn, MofNCompleteColumn, Progress,
                                           TextColumn, TimeRemainingColumn)

                self._bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                     TextColumn("{task.description}"),
                                     TimeRemainingColumn(), console=Console(stderr=True),
                                     transient=True)
                self._bar.start()
                self._task = self._bar.add_task("", total=total)
            self._bar.update(self._task, completed=done,
                             description=f"{self.failed} failed")
            return
        if self._quiet:
            return
        now = self._clock()
        if done == total or done % max(1, total // 20) == 0 or now - self._last > 10:
            self._last = now
            typer.echo(f"sweep: {done}/{total} points done, {self.failed} failed", err=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


GridOpt = Annotated[Optional[list[str]], typer.Option(
    "--grid", help="A swept key and its values: a list, linspace(a,b,n) or "
                   "logspace(a,b,n) (numpy's meaning: 10**a to 10**b), e.g. --grid "
                   "weights.S=logspace(-3,2,11) (repeatable: a Cartesian product; "
                   "parsed, never evaluated).", show_default=False, metavar="KEY=VALUES")]
ZipOpt = Annotated[Optional[list[str]], typer.Option(
    "--zip", help="Keys whose values are paired element by element (repeatable, same "
                  "lengths), e.g. --zip weights.R=[0.1,1] --zip weights.S=[10,100].",
    show_default=False, metavar="KEY=VALUES")]
WorkersOpt = Annotated[Optional[int], typer.Option(
    "--workers", help="Local worker processes (default: the CPU count; 1: in this "
                      "process).", show_default=False, metavar="N", min=1)]
UntilOpt = Annotated[str, typer.Option(
    "--until", help="design (what 'ambctl design' runs) or simulate.", metavar="STAGE")]
ColumnsOpt = Annotated[Optional[list[str]], typer.Option(
    "--columns", help="The figures in sweep.csv, comma-separated (default: per "
                      "controller type), e.g. J,peak_force_rate,min_damping.",
    show_default=False, metavar="NAMES")]
ParetoOpt = Annotated[Optional[str], typer.Option(
    "--pareto", help="The two figures of pareto.png, both minimised (default: "
                     "J,peak_force_rate).", show_default=False, metavar="X,Y")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", help="Run the points on Dask: local:N (a LocalCluster of N workers) or "
                        "tcp://host:8786 (a running scheduler); needs ambctl\\[dask].",
    show_default=False, metavar="ADDRESS")]
SweepOutOpt = Annotated[Optional[Path], typer.Option(
    "--out", "-o", help="Output folder (default: output.dir of the config, else "
                        "out/<config file name>, with -sweep appended).",
    show_default=False, metavar="DIR")]


def _names(items) -> list[str] | None:
    if not items:
        return None
    return [n.strip() for item in items for n in item.split(",") if n.strip()]


@app.command()
def sweep(config: ConfigArg, grid: GridOpt = None, zip_: ZipOpt = None,
          workers: WorkersOpt = None, out: SweepOutOpt = None, until: UntilOpt = "design",
          allow_failures: Annotated[bool, typer.Option(
              "--allow-failures", help="Exit 0 when points failed (they are still "
                                       "reported).", metavar="")] = False,
          keep_points: Annotated[bool, typer.Option(
              "--keep-points", help="Also write each point's outputs under "
                                    "DIR/points/<id>/.", metavar="")] = False,
          columns: ColumnsOpt = None, pareto: ParetoOpt = None,
          scheduler: SchedulerOpt = None, set_: SetOpt = None,
          as_json: JsonOpt = False, debug: DebugOpt = False) -> None:
    """Run the design (or the simulation) over a grid of config values, for CI.

    Writes DIR/sweep.csv (a row per point: the swept values, its id, status,
    figures, error) and DIR/sweep.jsonl (full summaries), appended as each point
    finishes: a re-run of the same command resumes (finished points are
    skipped). Exit 0 if every point passed its design and checks: gates, 1 if
    some failed (0 with --allow-failures), 2 for bad input.
    """
    from .errors import AmbctlError

    progress = _SweepProgress(quiet=False)
    try:
        from .sweep import run_sweep

        with _blas_limit():
            result = run_sweep(config, grid=grid or (), zipped=zip_ or (),
                               overrides=set_ or (), until=until, workers=workers,
                               scheduler=scheduler, out=out, keep_points=keep_points,
                               columns=_names(columns),
                               pareto=_names([pareto] if pareto else None),
                               on_record=progress)
    except KeyboardInterrupt:
        progress.close()
        if debug:
            raise
        _emit({"status": "interrupted", "failures": ["interrupted (SIGINT)"]}, as_json,
              "interrupted: the finished points are in sweep.jsonl; the same command "
              "resumes", err=True)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except AmbctlError as exc:
        progress.close()
        _fail(exc, debug, as_json)
    except Exception as exc:  # noqa: BLE001 - reported, never a traceback
        progress.close()
        if debug:
            raise
        _emit({"status": "failed", "failures": [f"internal error in 'ambctl sweep': "
                                                f"{type(exc).__name__}: {exc}"]},
              as_json, f"internal error in 'ambctl sweep': {type(exc).__name__}: {exc}",
              err=True)
        raise typer.Exit(EXIT_FAILED) from None
    progress.close()
    bad = [(i, r) for i, r in enumerate(result.records) if r["status"] != "ok"]
    summary = {"status": result.status, "points": len(result.records),
               "ok": result.count("ok"), "failed": result.count("failed"),
               "invalid": result.count("invalid"), "ran": result.ran,
               "resumed": len(result.records) - result.ran, "out": str(result.out),
               "files": list(result.files), "keys": list(result.keys),
               "columns": list(result.columns), "shared_stages": list(result.shared),
               "notes": list(result.notes), "wall_s": result.wall_s,
               "failures": [{"point": i, "id": r["id"], "values": r["values"],
                             "status": r["status"], "error": r["error"]} for i, r in bad]}
    text = (f"sweep: {summary['points']} points ({result.ran} run, {summary['resumed']} "
            f"finished before): {summary['ok']} ok, {summary['failed']} failed, "
            f"{summary['invalid']} invalid" + (f"; run once: {', '.join(result.shared)}"
                                               if result.shared else "")
            + "".join(f"\nnote: {n}" for n in result.notes)
            + f"\nwrote {len(result.files)} files to {result.out}/")
    _emit(summary, as_json, text)
    if bad:
        lines = [f"point {i} ({', '.join(f'{k}={v}' for k, v in r['values'].items())}) "
                 f"{r['status']}: {r['error']}" for i, r in bad[:20]]
        more = f"\n  ... and {len(bad) - 20} more (sweep.csv)" if len(bad) > 20 else ""
        typer.echo(("INVALID" if result.count("invalid") else "FAILED") + " points:\n  "
                   + "\n  ".join(lines) + more, err=True)
    if result.count("invalid"):
        raise typer.Exit(EXIT_BAD_INPUT)
    if result.count("failed") and not allow_failures:
        raise typer.Exit(EXIT_FAILED)


@app.command()
def schema() -> None:
    """Print the config's JSON Schema (for editors)."""
    from .config import schema as config_schema

    typer.echo(json.dumps(config_schema(), indent=2))


def main() -> None:
    """Entry point of the ``ambctl`` console script."""
    app(prog_name="ambctl")


if __name__ == "__main__":  # pragma: no cover
    main()
    sys.exit(0)
