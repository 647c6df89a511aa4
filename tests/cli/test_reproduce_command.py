"""``smtrack reproduce`` end to end, and its input errors."""

import json

import pytest

from smtrack_blocks.cli import main as cli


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
        if name == "smtrack_blocks.cli.sweep_commands":
            raise ImportError("No module named 'dask'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(cli.importlib, "import_module", no_dask)
    assert cli.main(["robustness"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'smtrack_blocks[dist]'" in err and "dask" in err


def test_help_imports_neither_the_engine_nor_python_control():
    import subprocess
    import sys

    script = ("import sys\n"
              "from smtrack_blocks.cli.main import build_parser\n"
              "build_parser().format_help()\n"
              "print(sorted(m for m in ('numba', 'control', 'dask', 'fmpy',"
              " 'scipy') if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", script],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_cache_prints_its_folder_and_a_key_of_every_version(
        tmp_path, capsys, monkeypatch):
    pytest.importorskip("numba")
    import numba
    import numpy

    import smtrack_blocks

    monkeypatch.setenv("SMTRACK_CACHE_DIR", str(tmp_path / "kernels"))
    assert cli.main(["cache"]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "kernels")
    assert cli.main(["cache", "--key"]) == 0
    key = capsys.readouterr().out.strip()
    for part in (smtrack_blocks.__version__, f"numba{numba.__version__}",
                 f"numpy{numpy.__version__}"):
        assert part in key
    assert " " not in key and len(key) < 200


def test_warmup_compiles_then_finds_the_papers_kernels(capsys):
    pytest.importorskip("numba")
    assert cli.main(["warmup", "--scenario", "fig3", "--scenario", "fig5",
                     "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    # fig3 and fig5 share one diagram's structure: one kernel
    assert "1 kernels ready" in out and "fig3: kernel" in out
    assert cli.main(["warmup", "--scenario", "fig3", "--jobs", "1"]) == 0
    assert "kernel loaded" in capsys.readouterr().out
