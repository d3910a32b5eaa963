"""A sweep's files in its out dir, written so that a sweep killed at any moment resumes.

- ``sweep.jsonl``: one JSON record per finished point (its id, values, status, figures,
  failures, wall time and full summary), appended, flushed and fsync'ed as each point
  finishes. It is what a re-run reads: a point whose id is in it is finished and skipped;
  a last line cut off by a kill is dropped.
- ``sweep.csv``: one row per finished point, appended and flushed (not fsync'ed: a
  re-run rewrites it from ``sweep.jsonl``) while the sweep runs (in the order the points
  finish); at the end both files are rewritten in the grid's
  order (``point`` column), each atomically (a temporary file renamed over it), so the
  same sweep gives the same files whatever the number of workers (apart from wall
  times).
- ``points/<id>/``: each point's own outputs (``--keep-points``), as ``ambctl design``
  writes them (with their own manifest).
- ``sweep.json``, ``pareto.png``, ``sweep_<key>.png`` at the end, and the manifest
  ``ambctl-run.json`` last: a folder with the manifest holds one finished sweep. While a
  sweep runs there is no manifest (it is removed first); the files the previous run
  listed are remembered in ``.ambctl-sweep-journal.json`` and removed at the end if this
  run does not write them.

The folder is locked (``flock``) for the whole sweep: two sweeps into one folder run one
after the other (the second then finds the first's points finished).
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
import shutil
import typing
from pathlib import Path

from .figures import figures_of

MANIFEST = "ambctl-run.json"
JOURNAL = ".ambctl-sweep-journal.json"
CSV, JSONL, SUMMARY = "sweep.csv", "sweep.jsonl", "sweep.json"
POINTS = "points"


def cell(value: typing.Any) -> str:
    """A value as a CSV cell: empty for None, ``true``/``false``, the shortest repr of a
    float that reads back the same, JSON for a list.

    Parameters
    ----------
    value : object
        The value.

    Returns
    -------
    str
    """
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, allow_nan=True)
    return str(value)


def header(keys: typing.Sequence[str], columns: typing.Sequence[str]) -> list[str]:
    """The CSV header: ``point``, the swept keys, ``id``, ``status``, the figures (their
    plain names; the units are in ``sweep.json`` and ``FIGURES``), ``error``.

    Parameters
    ----------
    keys : sequence of str
        The swept keys.
    columns : sequence of str
        The figures.

    Returns
    -------
    list of str
    """
    return ["point", *keys, "id", "status", *columns, "error"]


def row(index: int, record: dict, keys: typing.Sequence[str],
        columns: typing.Sequence[str]) -> list[str]:
    """One point's CSV row.

    Parameters
    ----------
    index : int
        Its place in the grid.
    record : dict
        Its record (``points.run_point``).
    keys : sequence of str
        The swept keys.
    columns : sequence of str
        The figures.

    Returns
    -------
    list of str
    """
    figs = figures_of(record.get("summary") or {}, record, columns)
    return [str(index), *[cell(record["values"].get(k)) for k in keys], record["id"],
            record["status"], *[cell(figs[c]) for c in columns],
            (record.get("error") or "").replace("\n", " ")]


def _csv_text(rows: typing.Iterable[list[str]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    for r in rows:
        writer.writerow(r)
    return buf.getvalue()


def write_atomic(path: Path, data: bytes) -> None:
    """Write a file through a temporary file renamed over it (fsync'ed first).

    Parameters
    ----------
    path : Path
        The file.
    data : bytes
        Its content.
    """
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def read_records(path: Path) -> dict[str, dict]:
    """The finished points' records of a ``sweep.jsonl``, by id.

    Parameters
    ----------
    path : Path
        The file (missing: none).

    Returns
    -------
    dict of str to dict
        A line that is not one whole JSON record (the last one, cut off by a kill) is
        dropped.
    """
    out: dict[str, dict] = {}
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return out
    for line in text.splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if isinstance(rec, dict) and isinstance(rec.get("id"), str) and "status" in rec:
            out[rec["id"]] = rec
    return out


class SweepDir:
    """The out dir of a running sweep (a context manager that holds its lock).

    Parameters
    ----------
    folder : str or Path
        The out dir (created if missing).
    keys : sequence of str
        The swept keys.
    columns : sequence of str
        The figures of the CSV.
    ids : sequence of str
        Every point's id, in the grid's order.
    """

    def __init__(self, folder, keys, columns, ids):
        self.folder = Path(folder)
        self.keys, self.columns = list(keys), list(columns)
        self.ids = list(ids)
        self.index = {pid: i for i, pid in enumerate(self.ids)}
        self.records: dict[str, dict] = {}
        self._fd = None
        self._jsonl = self._csv = None

    def __enter__(self):
        self.folder.mkdir(parents=True, exist_ok=True)
        self._fd = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY)
        fcntl.flock(self._fd, fcntl.LOCK_EX)
        self._start()
        return self

    def __exit__(self, *exc):
        for fh in (self._jsonl, self._csv):
            if fh is not None:
                fh.close()
        self._jsonl = self._csv = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        return False

    def _start(self) -> None:
        """Remove the manifest (remembering the files it listed), read the finished
        points, and rewrite both files with the current sweep's points only."""
        old = set()
        journal = self.folder / JOURNAL
        for path, key in ((journal, "old"), (self.folder / MANIFEST, "files")):
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
                old.update(n for n in data.get(key, []) if isinstance(n, str)
                           and n and "/" not in n and n not in (".", ".."))
            except (OSError, ValueError, AttributeError):
                pass
        write_atomic(journal, json.dumps({"old": sorted(old)}).encode())
        (self.folder / MANIFEST).unlink(missing_ok=True)
        found = read_records(self.folder / JSONL)
        self.records = {pid: rec for pid, rec in found.items() if pid in self.index}
        self._rewrite()
        self._jsonl = open(self.folder / JSONL, "a", encoding="utf-8")
        self._csv = open(self.folder / CSV, "a", encoding="utf-8", newline="")

    def finished(self, pid: str, *, need_files: bool = False) -> bool:
        """Whether the point is finished (with its ``points/<id>/`` folder, if asked).

        Parameters
        ----------
        pid : str
            The point's id.
        need_files : bool
            Also require its kept outputs (``--keep-points``).

        Returns
        -------
        bool
        """
        if pid not in self.records:
            return False
        return not need_files or (self.folder / POINTS / pid / MANIFEST).is_file()

    def _ordered(self) -> list[dict]:
        return sorted(self.records.values(), key=lambda r: self.index[r["id"]])

    def _rewrite(self) -> None:
        recs = self._ordered()
        write_atomic(self.folder / JSONL, "".join(
            json.dumps(r, allow_nan=True, sort_keys=True) + "\n" for r in recs).encode())
        rows = [header(self.keys, self.columns)]
        rows += [row(self.index[r["id"]], r, self.keys, self.columns) for r in recs]
        write_atomic(self.folder / CSV, _csv_text(rows).encode())

    def add(self, record: dict) -> None:
        """Record a finished point: one line appended to each file, both flushed and
        the JSONL fsync'ed (the CSV is rebuilt from it when a sweep resumes).

        Parameters
        ----------
        record : dict
            Its record (``points.run_point``, without ``files``).
        """
        pid = record["id"]
        self.records[pid] = record
        self._jsonl.write(json.dumps(record, allow_nan=True, sort_keys=True) + "\n")
        self._csv.write(_csv_text([row(self.index[pid], record, self.keys,
                                       self.columns)]))
        for fh in (self._jsonl, self._csv):
            fh.flush()
        # only the JSONL is what a re-run reads (and rebuilds the CSV from): one fsync
        os.fsync(self._jsonl.fileno())

    def finish(self, extra: dict[str, bytes], manifest: dict,
               point_dirs: typing.Sequence[str]) -> list[str]:
        """Rewrite both files in the grid's order, write the other files, remove what
        the previous run wrote and this one did not, and write the manifest last.

        Parameters
        ----------
        extra : dict of str to bytes
            The other files (``sweep.json``, the plots).
        manifest : dict
            The manifest's fields (``files`` is added).
        point_dirs : sequence of str
            The ids whose ``points/<id>/`` folders belong to this sweep; other point
            folders that ambctl wrote are removed.

        Returns
        -------
        list of str
            The files written, the manifest last.
        """
        for fh in (self._jsonl, self._csv):
            fh.close()
        self._jsonl = self._csv = None
        self._rewrite()
        for name, data in extra.items():
            write_atomic(self.folder / name, data)
        names = sorted({CSV, JSONL, *extra})
        journal = self.folder / JOURNAL
        try:
            old = json.loads(journal.read_text(encoding="utf-8")).get("old", [])
        except (OSError, ValueError, AttributeError):
            old = []
        for name in set(old) - set(names) - {MANIFEST, JOURNAL}:
            target = self.folder / name
            if target.is_file() or target.is_symlink():
                target.unlink()
        keep = set(point_dirs)
        points = self.folder / POINTS
        if points.is_dir():
            for sub in points.iterdir():
                if sub.name not in keep and (sub / MANIFEST).is_file():
                    shutil.rmtree(sub, ignore_errors=True)
            if not any(points.iterdir()):
                points.rmdir()
        body = dict(manifest, files=names, point_dirs=[f"{POINTS}/{p}"
                                                       for p in sorted(keep)])
        write_atomic(self.folder / MANIFEST, (json.dumps(body, indent=2) + "\n").encode())
        journal.unlink(missing_ok=True)
        return names + [MANIFEST]
