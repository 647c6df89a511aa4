"""Trajectories of a sweep, kept on request as Parquet chunks beside the CSV.

``sweep(..., out='runs.csv', trajectories=True)`` writes, for chunk 42,
``runs.csv.parts/traj-000042.parquet``: one row per run and kept sample
(``run_id``, ``time``, then every state and output of the loop, by label),
written atomically before the chunk's CSV, and stamped in its Parquet
metadata with the sweep's fingerprint.  A chunk counts as done only when
both files are this sweep's and whole.  :func:`read_trajectories` reads
them back.

Trajectories are large (a 60 s run of the dynamic loop at 1 ms, 27 signals,
is 13 MiB), so the sweep estimates them before the first run
(:func:`estimate`): a chunk that would not fit in the available memory is
an error, a total beyond the free disk space a warning.
``trajectory_stride`` keeps every k-th sample.

Parquet (pyarrow, the ``traj`` extra) because it is columnar and
compressed, and pandas, Dask and polars read it directly.
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ..framework.checks import check_memory
from .space import RUN_ID

__all__ = ["TIME", "parts_folder", "signal_columns", "kept_samples", "chunk_frame", "estimate",
           "check_estimate", "write", "problem", "read_trajectories"]

TIME = "time"
_STAMP_KEY = b"smtrack-sweep"


def parts_folder(csv: Path) -> Path:
    """The sidecar folder of a sweep's result CSV: ``out + '.parts'``."""
    return csv.with_name(csv.name + ".parts")


def signal_columns(state_labels, output_labels) -> list[str]:
    """Column names of the signals: the states', then the outputs' labels
    (an output that shares a state's label is written ``output:<label>``)."""
    states = [str(s) for s in state_labels]
    taken = set(states)
    return states + [f"output:{o}" if o in taken else str(o)
                     for o in output_labels]


def kept_samples(samples: int, stride: int) -> np.ndarray:
    """Indices of the samples kept: every ``stride``-th, and the last."""
    return np.unique(np.r_[np.arange(0, samples, stride), samples - 1])


def chunk_frame(run_ids, time, states, outputs, columns, stride: int
                ) -> pd.DataFrame:
    """One chunk's trajectories in long form.

    Parameters
    ----------
    run_ids : array_like of int, shape (R,)
    time : ndarray, shape (nT,)
    states, outputs : ndarray, shape (R, nstates, nT) and (R, noutputs, nT)
    columns : list of str
        :func:`signal_columns` of the system.
    stride : int
        Keep every ``stride``-th sample (the last one always).
    """
    keep = kept_samples(len(time), stride)
    t = np.asarray(time)[keep]
    values = np.concatenate([np.asarray(states), np.asarray(outputs)],
                            axis=1)[:, :, keep]          # (R, signals, k)
    nruns = values.shape[0]
    data = {RUN_ID: np.repeat(np.asarray(run_ids, np.int64), len(t)),
            TIME: np.tile(t, nruns)}
    for j, name in enumerate(columns):
        data[name] = values[:, j, :].reshape(-1)
    return pd.DataFrame(data)


def estimate(runs: int, chunk_size: int, samples: int, signals: int,
             stride: int) -> dict:
    """Bytes of the trajectories (uncompressed): ``per_run``, ``chunk``
    (one chunk, as the runner returns it and as the frame written) and
    ``total``."""
    kept = len(kept_samples(samples, stride))
    per_run = kept * (signals + 2) * 8
    return {"per_run": per_run, "chunk": 3 * per_run * min(chunk_size, runs),
            "total": per_run * runs, "samples_kept": kept}


def check_estimate(sizes: dict, folder: Path) -> None:
    """Refuse a chunk beyond the available memory; warn when the total
    exceeds the free disk space of ``folder`` (Parquet compresses, so it
    may still fit)."""
    check_memory(sizes["chunk"], f"one chunk of trajectories "
                 f"({sizes['per_run'] / 2**20:.3g} MiB per run)",
                 "use a smaller chunk_size, a larger trajectory_stride or a "
                 "coarser dt")
    probe = folder if folder.exists() else folder.parent
    free = shutil.disk_usage(probe).free
    if sizes["total"] > free:
        warnings.warn(
            f"the trajectories take up to {sizes['total'] / 2**30:.3g} GiB "
            f"uncompressed and {str(probe)!r} has {free / 2**30:.3g} GiB "
            f"free; Parquet compression may make them fit, else the sweep "
            f"stops with the chunks saved so far", RuntimeWarning,
            stacklevel=4)


def write(frame: pd.DataFrame, path: Path, fingerprint: str) -> None:
    """Write ``frame`` as Parquet at ``path`` atomically, stamped with the
    sweep's ``fingerprint``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({
        **(table.schema.metadata or {}), _STAMP_KEY: fingerprint.encode()})
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def problem(path: Path, fingerprint: str, rows: int) -> str | None:
    """Why the Parquet chunk at ``path`` is not usable (None if it is)."""
    import pyarrow.parquet as pq

    if not path.exists():
        return "is missing"
    try:
        meta = pq.read_metadata(path)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several kinds
        return f"cannot be read ({type(exc).__name__}: {exc})"
    stamp = (meta.metadata or {}).get(_STAMP_KEY)
    if stamp != fingerprint.encode():
        return "was written by another sweep"
    if meta.num_rows != rows:
        return f"holds {meta.num_rows} rows, not {rows}"
    return None


def read_trajectories(out, runs=None, columns=None) -> pd.DataFrame:
    """The trajectories a sweep kept (``trajectories=True``).

    Parameters
    ----------
    out : str or path-like
        The sweep's result CSV.
    runs : sequence of int, optional
        Run ids to read (default: all).
    columns : sequence of str, optional
        Signals to read (``run_id`` and ``time`` always come).

    Returns
    -------
    pandas.DataFrame
        Long form: ``run_id``, ``time`` and one column per signal, ordered
        by run id and time.
    """
    import pyarrow.dataset as ds

    parts = parts_folder(Path(out))
    files = sorted(parts.glob("traj-*.parquet")) if parts.exists() else []
    if not files:
        raise FileNotFoundError(
            f"no trajectories beside out = {str(out)!r} (no "
            f"{str(parts / 'traj-*.parquet')!r}); run the sweep with "
            f"trajectories=True")
    dataset = ds.dataset([str(f) for f in files], format="parquet")
    wanted = None if columns is None else [RUN_ID, TIME, *[
        c for c in columns if c not in (RUN_ID, TIME)]]
    where = None if runs is None else ds.field(RUN_ID).isin(
        [int(r) for r in runs])
    frame = dataset.to_table(columns=wanted, filter=where).to_pandas()
    return frame.sort_values([RUN_ID, TIME], kind="stable",
                             ignore_index=True)
