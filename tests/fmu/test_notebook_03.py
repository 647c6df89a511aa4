"""Execute notebooks/03_fmu_cosimulation.ipynb (it asserts its own results)."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "03_fmu_cosimulation.ipynb"


def test_notebook_03_runs(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [out for cell in nb.cells if cell.cell_type == "code"
              for out in cell.get("outputs", []) if out.output_type == "error"]
    assert not errors
    text = "".join(out.get("text", "") for cell in nb.cells
                   if cell.cell_type == "code" for out in cell.get("outputs", []))
    assert "ME vs Python plant" in text and "validation messages: []" in text
