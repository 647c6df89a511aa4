"""Where a sweep keeps its results: a CSV plus a sidecar folder of chunks.

For ``out = 'runs.csv'`` the sweep writes

``runs.csv.parts/spec.json``
    What was asked for (scenario, space, seed, engine settings, chunk size,
    runner) and a hash of the run table.  A sweep started again with the
    same ``out`` resumes only if its spec is equal, else it refuses.
``runs.csv.parts/chunk-000042.csv``
    The results of chunk 42 (``run_id`` and metrics), written atomically as
    soon as that chunk finishes, so an interruption loses at most the
    chunks still running.
``runs.csv``
    The finished table (parameters, metrics, ``success``), written when the
    last chunk is in.  Re-running a finished sweep computes nothing and
    reads it back from the chunks.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from .space import RUN_ID

__all__ = ["SweepStore", "to_jsonable"]

_CHUNK = re.compile(r"^chunk-(\d+)\.csv$")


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


def _atomic_write_csv(frame: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    frame.to_csv(tmp, index=False)
    os.replace(tmp, path)  # a reader never sees half a chunk


def read_csv(path) -> pd.DataFrame:
    """Read a sweep CSV (pandas >= 3 parses floats round-trip exactly;
    older pandas needs ``float_precision='round_trip'``)."""
    major = int(pd.__version__.split(".")[0])
    if major >= 3:
        return pd.read_csv(path)
    return pd.read_csv(path, float_precision="round_trip")


class SweepStore:
    """The files of one sweep output (see the module docs).

    Parameters
    ----------
    out : str or path-like
        Path of the result CSV; the sidecar folder is ``out + '.parts'``.
    """

    def __init__(self, out):
        self.csv = Path(out)
        self.parts = self.csv.with_name(self.csv.name + ".parts")
        self.spec_path = self.parts / "spec.json"

    def open(self, spec: Mapping) -> None:
        """Create the sidecar, or check that it holds the same sweep.

        Raises
        ------
        ValueError
            If ``out`` holds another sweep, or is a file that no sweep wrote.
        """
        spec = to_jsonable(spec)
        if self.spec_path.exists():
            saved = json.loads(self.spec_path.read_text())
            if saved != spec:
                keys = sorted(k for k in set(saved) | set(spec)
                              if saved.get(k) != spec.get(k))
                detail = "; ".join(f"{k}: saved {saved.get(k)!r}, now "
                                   f"{spec.get(k)!r}" for k in keys)
                raise ValueError(
                    f"out = {str(self.csv)!r} holds a different sweep, so it "
                    f"cannot be resumed ({detail}); use another out or "
                    f"delete {str(self.parts)!r} and {str(self.csv)!r}")
            return
        if self.csv.exists():
            raise ValueError(
                f"out = {str(self.csv)!r} exists but has no sweep folder "
                f"{str(self.parts)!r}; refusing to overwrite a file no sweep "
                f"wrote")
        self.parts.mkdir(parents=True, exist_ok=True)
        tmp = self.spec_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(spec, indent=1, sort_keys=True))
        os.replace(tmp, self.spec_path)

    def chunk_path(self, chunk: int) -> Path:
        return self.parts / f"chunk-{chunk:06d}.csv"

    def done(self, expected: Mapping[int, np.ndarray]) -> dict[int, pd.DataFrame]:
        """Saved chunks whose run ids are exactly the expected ones."""
        out = {}
        if not self.parts.exists():
            return out
        for path in self.parts.iterdir():
            match = _CHUNK.match(path.name)
            if not match:
                continue
            chunk = int(match.group(1))
            if chunk not in expected:
                continue
            frame = read_csv(path)
            if RUN_ID in frame and np.array_equal(
                    frame[RUN_ID].to_numpy(), expected[chunk]):
                out[chunk] = frame
        return out

    def save_chunk(self, chunk: int, frame: pd.DataFrame) -> None:
        _atomic_write_csv(frame, self.chunk_path(chunk))

    def save_table(self, frame: pd.DataFrame) -> None:
        _atomic_write_csv(frame, self.csv)
