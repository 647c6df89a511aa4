"""Where a sweep keeps its results: a CSV plus a sidecar folder of chunks.

For ``out = 'runs.csv'`` the sweep writes

``runs.csv.parts/spec.json``
    What was asked for (scenario, space, seed, engine settings, chunk size,
    runner) and a hash of the run table; its hash is the sweep's
    *fingerprint*.  Created atomically and exclusively; a sweep started
    again with the same ``out`` resumes only if its spec is equal, else it
    refuses.
``runs.csv.parts/chunk-000042.csv``
    The results of chunk 42 (``run_id`` and metrics), written atomically as
    soon as that chunk finishes, so an interruption loses at most the
    chunks still running.  Its first line, ``# smtrack-sweep <fingerprint>
    rows=<n> sha256=<hash of the rest>``, says which sweep wrote it: a
    chunk of another sweep, a torn or undecodable one is recomputed, with
    a warning naming the file.
``runs.csv.parts/traj-000042.parquet``
    With ``trajectories=True``, chunk 42's trajectories (see
    :mod:`.trajectories`), written just before its CSV; a chunk whose
    Parquet file is missing, torn or another sweep's is recomputed.
``runs.csv.parts/.lock``
    Held (``filelock``) while a sweep runs on ``out``: a second identical
    sweep waits and then finds every chunk done; a different sweep, once it
    gets the lock, refuses.
``runs.csv``
    The finished table (parameters, metrics, ``success``), written when the
    last chunk is in.  Re-running a finished sweep computes nothing and
    reads it back from the chunks.

Why: without the fingerprint a seed-2 sweep on the output of a seed-1
sweep whose ``spec.json`` was lost reused all its rows, and two sweeps
started at once mixed their rows (measured in issue 11).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import warnings
from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from . import trajectories
from .space import RUN_ID

__all__ = ["SweepStore", "to_jsonable", "read_csv", "fingerprint"]

_CHUNK = re.compile(r"^chunk-(\d+)\.csv$")
_STAMP = re.compile(r"^# smtrack-sweep ([0-9a-f]{64}) rows=(\d+) "
                    r"sha256=([0-9a-f]{64})$")


def to_jsonable(value):
    """``value`` with tuples, numpy scalars and arrays turned into JSON types."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def fingerprint(spec: Mapping) -> str:
    """Hash of a sweep's spec (its canonical JSON)."""
    text = json.dumps(to_jsonable(spec), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _atomic_write_text(text: str, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)  # a reader never sees half a file


def _read_frame(text: str) -> pd.DataFrame:
    """A sweep CSV (pandas >= 3 parses floats round-trip exactly; older
    pandas needs ``float_precision='round_trip'``)."""
    major = int(pd.__version__.split(".")[0])
    if major >= 3:
        return pd.read_csv(io.StringIO(text))
    return pd.read_csv(io.StringIO(text), float_precision="round_trip")


def read_csv(path) -> pd.DataFrame:
    """Read a sweep's result CSV."""
    return _read_frame(Path(path).read_text())


class SweepStore:
    """The files of one sweep output (see the module docs).

    Parameters
    ----------
    out : str or path-like
        Path of the result CSV; the sidecar folder is ``out + '.parts'``.
    """

    def __init__(self, out):
        self.csv = Path(out)
        self.parts = trajectories.parts_folder(self.csv)
        self.spec_path = self.parts / "spec.json"
        self.lock_path = self.parts / ".lock"
        self.fingerprint: str | None = None

    # -- the whole sweep -----------------------------------------------------
    def preflight(self) -> None:
        """Fail before any work if ``out`` is a file no sweep wrote, or if
        it cannot be written.

        Raises
        ------
        ValueError
            If ``out`` exists without a sweep folder beside it.
        PermissionError
            Naming the folder or file that cannot be written.
        """
        if self.csv.exists() and not self.parts.exists():
            raise ValueError(
                f"out = {str(self.csv)!r} exists but no sweep wrote it (there "
                f"is no {str(self.parts)!r} beside it); refusing to "
                f"overwrite it")
        folder = self.parts if self.parts.exists() else self.csv.parent
        probe = folder / f".smtrack-write-test.{os.getpid()}"
        try:
            probe.write_text("")
            probe.unlink()
            for path in (self.csv, self.spec_path):
                if path.exists() and not os.access(path, os.W_OK):
                    raise PermissionError(f"{str(path)!r} is read-only")
        except OSError as exc:
            raise PermissionError(
                f"out = {str(self.csv)!r} cannot be written ({exc}); choose "
                f"another out or make {str(folder)!r} writable") from None

    @contextlib.contextmanager
    def locked(self, wait_message: str):
        """Hold the sweep's lock for the ``with`` block; say once that we
        wait if another sweep holds it."""
        from filelock import FileLock, Timeout

        self.parts.mkdir(parents=True, exist_ok=True)
        lock = FileLock(str(self.lock_path))
        try:
            lock.acquire(timeout=1.0)
        except Timeout:
            warnings.warn(wait_message, RuntimeWarning, stacklevel=3)
            lock.acquire()
        try:
            yield
        finally:
            lock.release()

    def open(self, spec: Mapping) -> None:
        """Create the spec, or check that ``out`` holds the same sweep (call
        with the lock held).

        Raises
        ------
        ValueError
            If ``out`` holds another sweep, or is a file that no sweep wrote.
        """
        spec = to_jsonable(spec)
        self.fingerprint = fingerprint(spec)
        saved = self._saved_spec()
        if saved is not None:
            self._refuse_other(saved, spec)
            return
        if self.csv.exists() and not any(self.parts.glob("chunk-*.csv")):
            raise ValueError(
                f"out = {str(self.csv)!r} exists but {str(self.parts)!r} "
                f"holds neither a spec nor any chunk, so no sweep can be "
                f"shown to have written it; refusing to overwrite it")
        self.parts.mkdir(parents=True, exist_ok=True)
        tmp = self.spec_path.with_name(f".spec.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(spec, indent=1, sort_keys=True))
        try:
            os.link(tmp, self.spec_path)    # atomic, and only if absent
        except FileExistsError:
            tmp.unlink()
            return self.open(spec)
        tmp.unlink()

    def _peek_spec(self) -> dict | None:
        """The saved spec, read without the lock and without a word: None
        if there is none yet or it is torn (open() deals with that)."""
        try:
            saved = json.loads(self.spec_path.read_text())
        except (OSError, ValueError, UnicodeDecodeError):
            return None
        return saved if isinstance(saved, dict) else None

    def saved_chunk_size(self) -> int | None:
        """The chunk size of the sweep saved in ``out``, or None if there
        is no readable spec holding one (then the spec's own checks speak)."""
        size = (self._peek_spec() or {}).get("chunk_size")
        valid = isinstance(size, int) and not isinstance(size, bool) \
            and size >= 1
        return size if valid else None

    def check_same(self, spec: Mapping) -> None:
        """Refuse at once (before waiting for the lock) if ``out`` holds a
        readable spec of another sweep."""
        saved = self._peek_spec()
        if saved is not None:
            self._refuse_other(saved, to_jsonable(spec))

    def _refuse_other(self, saved: Mapping, spec: Mapping) -> None:
        if saved == spec:
            return
        keys = sorted(k for k in set(saved) | set(spec)
                      if saved.get(k) != spec.get(k))
        detail = "; ".join(f"{k}: saved {saved.get(k)!r}, now "
                           f"{spec.get(k)!r}" for k in keys)
        raise ValueError(
            f"out = {str(self.csv)!r} holds a different sweep, so it "
            f"cannot be resumed ({detail}); use another out or "
            f"delete {str(self.parts)!r} and {str(self.csv)!r}")

    def _saved_spec(self):
        """The saved spec, or None if there is none or it is unreadable (a
        warning names the file; the chunks' fingerprints keep it safe)."""
        if not self.spec_path.exists():
            if any(self.parts.glob("chunk-*.csv")):
                warnings.warn(
                    f"{str(self.spec_path)!r} is missing; writing it again. "
                    f"Chunks are reused only where their fingerprint is "
                    f"this sweep's", RuntimeWarning, stacklevel=3)
            return None
        try:
            return json.loads(self.spec_path.read_text())
        except (ValueError, UnicodeDecodeError) as exc:
            warnings.warn(
                f"{str(self.spec_path)!r} is unreadable ({exc}); writing it "
                f"again. Chunks are reused only where their fingerprint is "
                f"this sweep's", RuntimeWarning, stacklevel=3)
            self.spec_path.unlink()
            return None

    # -- chunks --------------------------------------------------------------
    def chunk_path(self, chunk: int) -> Path:
        return self.parts / f"chunk-{chunk:06d}.csv"

    def trajectory_path(self, chunk: int) -> Path:
        return self.parts / f"traj-{chunk:06d}.parquet"

    def done(self, expected: Mapping[int, np.ndarray],
             trajectory_rows: int | None = None) -> dict[int, pd.DataFrame]:
        """Saved chunks of this sweep whose run ids are exactly the expected
        ones (and, if ``trajectory_rows`` (rows per run) is given, whose
        trajectories are saved whole).  Any other chunk file is left to be
        recomputed, with a warning naming it."""
        out, unusable = {}, []
        if not self.parts.exists():
            return out
        for path in sorted(self.parts.iterdir()):
            match = _CHUNK.match(path.name)
            if not match or int(match.group(1)) not in expected:
                continue
            chunk = int(match.group(1))
            frame, why = self._read_chunk(path, expected[chunk])
            if frame is not None and trajectory_rows is not None:
                traj = self.trajectory_path(chunk)
                why = trajectories.problem(
                    traj, self.fingerprint,
                    trajectory_rows * len(expected[chunk]))
                if why is not None:
                    frame, path = None, traj
            if frame is None:
                unusable.append(f"{path.name} {why}")
            else:
                out[chunk] = frame
        if unusable:
            warnings.warn(f"{len(unusable)} chunk file(s) in "
                          f"{str(self.parts)!r} are not usable, their runs "
                          f"are computed again: " + "; ".join(unusable),
                          RuntimeWarning, stacklevel=3)
        return out

    def _read_chunk(self, path: Path, run_ids: np.ndarray):
        """``(frame, None)``, or ``(None, why it is not usable)``."""
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            return None, f"cannot be read ({exc})"
        head, _, body = text.partition("\n")
        stamp = _STAMP.match(head)
        if stamp is None:
            return None, "has no sweep stamp (empty, torn or foreign)"
        if stamp.group(1) != self.fingerprint:
            return None, "was written by another sweep"
        if hashlib.sha256(body.encode()).hexdigest() != stamp.group(3):
            return None, "does not match its checksum (torn)"
        try:
            frame = _read_frame(body)
        except (ValueError, pd.errors.ParserError) as exc:
            return None, f"cannot be decoded ({exc})"
        if len(frame) != int(stamp.group(2)) or RUN_ID not in frame or \
                not np.array_equal(frame[RUN_ID].to_numpy(), run_ids):
            return None, "holds other runs than its chunk's"
        return frame, None

    def save_chunk(self, chunk: int, frame: pd.DataFrame) -> None:
        """Write a chunk, stamped with this sweep's fingerprint."""
        body = frame.to_csv(index=False)
        digest = hashlib.sha256(body.encode()).hexdigest()
        _atomic_write_text(f"# smtrack-sweep {self.fingerprint} "
                           f"rows={len(frame)} sha256={digest}\n{body}",
                           self.chunk_path(chunk))

    def save_trajectories(self, chunk: int, frame: pd.DataFrame) -> None:
        """Write a chunk's trajectories (before its CSV: the CSV marks the
        chunk done)."""
        trajectories.write(frame, self.trajectory_path(chunk),
                           self.fingerprint)

    def save_table(self, frame: pd.DataFrame) -> None:
        _atomic_write_text(frame.to_csv(index=False), self.csv)
