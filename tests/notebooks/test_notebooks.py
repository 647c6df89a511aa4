"""Run the user-facing notebooks end to end.

nbclient stops at the first cell that raises, and the notebooks assert their
own results; each test also checks what the notebook shows.
"""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"

# several seconds each (clusters, FMU runs, compiles): pytest -m "not slow"
# leaves them out of the quick loop
pytestmark = pytest.mark.slow


def run_notebook(name: str, workdir: Path) -> list:
    """Execute ``notebooks/name`` in ``workdir``; return all cell outputs."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=900, kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}})
    client.execute()
    return [out for cell in nb.cells if cell.cell_type == "code"
            for out in cell.get("outputs", [])]


def text_of(outputs) -> str:
    return "".join(out.get("text", "") for out in outputs)


def images_in(outputs) -> int:
    return sum("image/png" in out.get("data", {}) for out in outputs)


def test_notebook_01_reproduces_fig3_block_by_block(tmp_path):
    outputs = run_notebook("01_reproduce_paper.ipynb", tmp_path)
    assert "steady-state max distance" in text_of(outputs)
    assert images_in(outputs) >= 1


def test_notebook_02_composes_user_blocks_on_the_compiled_engine(tmp_path):
    pytest.importorskip("numba")
    outputs = run_notebook("02_compose_your_own.ipynb", tmp_path)
    text = text_of(outputs)
    assert "engine: compiled" in text and "final value 1.0000" in text
    assert "engine compiled (RK45)" in text
    assert "digital step response: final value 1.0000" in text
    assert images_in(outputs) >= 3     # two step responses and the pursuit


def test_notebook_03_fmu_cosimulation(tmp_path):
    pytest.importorskip("fmpy")
    outputs = run_notebook("03_fmu_cosimulation.ipynb", tmp_path)
    text = text_of(outputs)
    assert "ME vs Python plant" in text and "validation messages: []" in text
    assert "impacts located" in text and "FMU vs Python end stop" in text
    assert images_in(outputs) >= 3


def test_notebook_04_monte_carlo(tmp_path):
    pytest.importorskip("numba")
    pytest.importorskip("dask")
    outputs = run_notebook("04_monte_carlo.ipynb", tmp_path)
    assert images_in(outputs) >= 2     # the trade-off plot and the histogram


def test_notebook_05_enclosing(tmp_path):
    pytest.importorskip("numba")
    outputs = run_notebook("05_enclosing.ipynb", tmp_path)
    text = text_of(outputs)
    assert "radius_error_max" in text and "collision bound from J(0)" in text
    assert "mass_0" in text
    assert images_in(outputs) >= 2     # the paths and J


def test_notebook_06_constraints_and_laws(tmp_path):
    pytest.importorskip("numba")
    outputs = run_notebook("06_constraints_and_laws.ipynb", tmp_path)
    text = text_of(outputs)
    assert "u_max = u0: the saturated run equals the free one sample for " \
           "sample: True" in text
    assert "capture_rate" in text and "STA L=200" in text
    assert "of the proven decay" in text and "notebook run time" in text
    assert images_in(outputs) >= 2     # the speed limit, the batch, u, STA


def test_notebook_07_testing_in_ci(tmp_path):
    pytest.importorskip("numba")
    outputs = run_notebook("07_testing_in_ci.ipynb", tmp_path)
    text = text_of(outputs)
    for loop in ("servo", "saturating_servo", "dynamic_loop"):
        assert f"step-response specs of '{loop}': 1 failed, 0 inconclusive" \
            in text
        assert f"step-response specs of '{loop}': 0 failed, 1 inconclusive" \
            in text
    assert text.count("passed: ") == 4      # three loops, and one decided


def test_notebook_08_live_tuning_headless(tmp_path):
    pytest.importorskip("numba")
    pytest.importorskip("ipywidgets")
    outputs = run_notebook("08_live_tuning.ipynb", tmp_path)
    widgets = [out for out in outputs if "application/vnd.jupyter.widget-"
               "view+json" in out.get("data", {})]
    assert len(widgets) == 2           # Fig. 3's explorer and the user's
    text = text_of(outputs)
    assert "mu = 0.3: steady-state max distance" in text
    assert "response = sb.simulate(sb.scenarios.get('fig3'), params=" in text
    assert "engine: compiled RK45" in text
