"""``smtrack reproduce`` end to end, and its input errors."""

import json

import pytest

from smtrack_blocks import cli


def test_reproduce_writes_figures_metrics_and_report(tmp_path, capsys):
    pytest.importorskip("numba")
    out = tmp_path / "figs"
    assert cli.main(["reproduce", "--figure", "1", "--figure", "2",
                     "--out", str(out), "--no-convergence"]) == 0
    assert (out / "fig1.png").stat().st_size > 0
    assert (out / "fig2.png").stat().st_size > 0
    data = json.loads((out / "metrics.json").read_text())
    assert set(data) == {"fig1", "fig2", "alpha10"}
    for key in ("final_distance", "steady_state_max_distance",
                "capture_time", "wall_seconds", "solver", "errors",
                "within_tolerance", "notes", "switching"):
        assert key in data["fig1"]
    assert data["fig1"]["solver"]["method"] == "RK45"
    # Law (7) slides (Filippov): no chattering band, no converged switch
    # rate (written "inf": JSON has no infinity).
    assert data["fig1"]["steady_state_max_distance"] < 1e-6
    assert data["fig1"]["switch_rate"] == "inf"
    assert data["fig1"]["within_tolerance"]["switch_rate"] is None
    assert data["fig1"]["switching"]["first_sliding"] < 1.0
    report = (out / "report.md").read_text()
    assert "Bound (16), alpha = 0.01 | 400 | 400" in report
    assert "Steady-state distance, alpha = 10 | <= 0.0015" in report
    assert "* **Sliding.** Law (7) slides on grad J = 0 from t = " in report
    # --no-convergence: no companion, so no error estimates, and it says so
    assert data["fig1"]["errors"]["capture_time"] is None
    assert "No error estimates were computed" in report


def test_reproduce_rejects_a_figure_the_paper_does_not_have(tmp_path, capsys):
    assert cli.main(["reproduce", "--figure", "9", "--out",
                     str(tmp_path)]) == 2
    assert "figure(s) [9] not in the paper; choose from 1-8" in \
        capsys.readouterr().err


def test_reproduce_names_an_output_folder_it_cannot_create(tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    assert cli.main(["reproduce", "--figure", "1", "--out",
                     str(blocker / "figs")]) == 2
    err = capsys.readouterr().err
    assert "parameter 'out'" in err and "cannot create the folder" in err


def test_a_command_whose_extra_is_missing_says_what_to_install(
        monkeypatch, capsys):
    import importlib
    real = importlib.import_module

    def no_dask(name, *args, **kwargs):
        if name == "smtrack_blocks.sweep.cli":
            raise ImportError("No module named 'dask'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(cli.importlib, "import_module", no_dask)
    assert cli.main(["robustness"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'smtrack_blocks[dist]'" in err and "dask" in err
