"""Execute notebooks/04_monte_carlo.ipynb (needs the compiled engine)."""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "04_monte_carlo.ipynb"


def _engine_ready() -> bool:
    try:
        from smtrack_blocks.compiled import simulate_batch
    except ImportError:
        return False
    return callable(simulate_batch)


@pytest.mark.skipif(not _engine_ready(),
                    reason="smtrack_blocks.compiled.simulate_batch has not "
                           "landed yet")
def test_notebook_04_runs(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code"
               for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2  # the trade-off plot and the histogram
