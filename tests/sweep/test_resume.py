"""Nothing lost: chunks saved as they finish, resume computes only the rest."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from smtrack_blocks.sweep import DEFAULT_CHUNK_SIZE, robustness, sweep
from smtrack_blocks.sweep.store import SweepStore, read_csv
from smtrack_blocks.sweep.stand_in import formula_runner

KW = dict(grid={"mu": [0.1, 0.2, 0.5]}, samples={"mass": (0.5, 1.5)},
          runs=7, seed=11, chunk_size=4, progress=False)  # 21 runs, 6 chunks


def test_interrupted_sweep_resumes_only_missing_chunks(tmp_path, counting):
    out = tmp_path / "mu_mass.csv"
    reference = sweep("fig3", runner=formula_runner, **KW)

    broken = counting(fail_on_call=3)  # dies while chunk 2 runs
    with pytest.raises(KeyboardInterrupt):
        sweep("fig3", runner=broken, out=out, **KW)
    assert not out.exists()
    saved = sorted(p.name for p in SweepStore(out).parts.glob("chunk-*.csv"))
    assert saved == ["chunk-000000.csv", "chunk-000001.csv"]

    resumed = counting()
    table = sweep("fig3", runner=resumed, out=out, **KW)
    assert resumed.calls == 4          # chunks 2..5 only
    assert resumed.runs == 21 - 8      # the rows not yet saved
    pd.testing.assert_frame_equal(table, reference, check_exact=True)
    pd.testing.assert_frame_equal(read_csv(out),
                                  reference, check_exact=True)

    again = counting()
    table2 = sweep("fig3", runner=again, out=out, **KW)
    assert again.calls == 0            # finished: nothing recomputed
    pd.testing.assert_frame_equal(table2, reference, check_exact=True)


def test_a_torn_chunk_file_is_recomputed(tmp_path, counting):
    out = tmp_path / "s.csv"
    sweep("fig3", runner=formula_runner, out=out, **KW)
    store = SweepStore(out)
    path = store.chunk_path(3)
    path.write_text(path.read_text().splitlines()[0] + "\n")  # header only
    out.unlink()
    runner = counting()
    with pytest.warns(RuntimeWarning, match="chunk-000003.csv does not "
                      "match its checksum"):
        table = sweep("fig3", runner=runner, out=out, **KW)
    assert (runner.calls, runner.runs) == (1, 4)
    assert len(table) == 21


def test_resume_refuses_a_different_sweep(tmp_path):
    out = tmp_path / "s.csv"
    sweep("fig3", runner=formula_runner, out=out, **KW)
    with pytest.raises(ValueError) as err:
        sweep("fig3", runner=formula_runner, out=out, **{**KW, "seed": 12})
    message = str(err.value)
    assert "different sweep" in message and "seed: saved 11, now 12" in message
    with pytest.raises(ValueError, match="chunk_size"):
        sweep("fig3", runner=formula_runner, out=out,
              **{**KW, "chunk_size": 5})
    with pytest.raises(ValueError, match="settings"):
        sweep("fig3", runner=formula_runner, out=out, horizon=30.0, **KW)
    spec = json.loads(SweepStore(out).spec_path.read_text())
    assert spec["seed"] == 11 and spec["runs_total"] == 21


def test_refuses_to_overwrite_a_foreign_file(tmp_path):
    out = tmp_path / "mine.csv"
    out.write_text("precious\n")
    with pytest.raises(ValueError, match="exists but no sweep wrote it"):
        sweep("fig3", runner=formula_runner, out=out, **KW)
    assert out.read_text() == "precious\n"
    assert not SweepStore(out).parts.exists()  # refused before any write


def test_robustness_resumes_too(tmp_path, counting):
    out = tmp_path / "mc.csv"
    broken = counting(fail_on_call=2)
    with pytest.raises(KeyboardInterrupt):
        robustness("fig3", runs=10, seed=2, chunk_size=3, out=out,
                   runner=broken, progress=False)
    resumed = counting()
    result = robustness("fig3", runs=10, seed=2, chunk_size=3, out=out,
                        runner=resumed, progress=False)
    assert (resumed.calls, resumed.runs) == (3, 7)
    fresh = robustness("fig3", runs=10, seed=2, chunk_size=3,
                       runner=formula_runner, progress=False)
    pd.testing.assert_frame_equal(result.table, fresh.table, check_exact=True)


def test_resume_without_a_chunk_size_keeps_the_saved_sweeps(tmp_path,
                                                           counting):
    # a sweep started with another chunk size (an older default, or its
    # own) resumes when chunk_size is left out, in its own chunks; a fresh
    # one takes the default
    out = tmp_path / "s.csv"
    default = {k: v for k, v in KW.items() if k != "chunk_size"}
    broken = counting(fail_on_call=3)
    with pytest.raises(KeyboardInterrupt):
        sweep("fig3", runner=broken, out=out, **KW)
    resumed = counting()
    table = sweep("fig3", runner=resumed, out=out, **default)
    assert (resumed.calls, resumed.runs) == (4, 21 - 8)
    assert json.loads(SweepStore(out).spec_path.read_text())[
        "chunk_size"] == 4
    pd.testing.assert_frame_equal(
        table, sweep("fig3", runner=formula_runner, **KW), check_exact=True)
    fresh = tmp_path / "fresh.csv"
    sweep("fig3", runner=formula_runner, out=fresh, **default)
    assert json.loads(SweepStore(fresh).spec_path.read_text())[
        "chunk_size"] == DEFAULT_CHUNK_SIZE
