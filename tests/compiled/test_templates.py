"""The templates: numba source kept as files and read as text into the
generated modules (smtrack_blocks.compiled.templates)."""

import ast
import re
from pathlib import Path

import pytest

from smtrack_blocks.compiled import templates
from smtrack_blocks.compiled.integrators import fixed_step
from smtrack_blocks.compiled.lanes.batch_kernel import LANE_METHODS

FOLDER = Path(templates.__file__).parent
NAMES = sorted(p.stem for p in FOLDER.glob("*.py") if p.stem != "__init__")
METHOD_TEMPLATES = {"fixed_step_loops": (*fixed_step.FIXED,
                                         fixed_step.DISCRETE),
                    "fixed_lane_groups": LANE_METHODS,
                    "fixed_step_events": fixed_step.FIXED}
# where a method template's stages come from, if not from itself
STAGES = {"fixed_step_events": "fixed_step_loops"}


@pytest.mark.parametrize("name", NAMES)
def test_every_template_has_a_cut_and_its_text_is_python(name):
    source = (FOLDER / f"{name}.py").read_text()
    assert source.count(f"\n{templates.CUT}\n") == 1
    for method in METHOD_TEMPLATES.get(name, [None]):
        code = (templates.method_text(name, method, STAGES.get(name))
                if method else templates.text(name))
        ast.parse(code)
        assert templates.CUT not in code
        assert "NAME" not in code and not re.search(r"\b_stage_", code)


def test_a_methods_stages_are_pasted_at_the_calls_indentation():
    code = templates.method_text("fixed_step_loops", "heun")
    stages = templates.body("fixed_step_loops", "_stage_heun")
    assert stages.startswith("for i in range(nx):\n")   # no docstring
    pasted = "".join(f"        {line}" for line in
                     stages.splitlines(keepends=True))
    assert ("        h = t_new - t\n" + pasted + "        t = t_new\n") in code
    assert "def _fixed_heun(" in code and "def _batch_heun(" in code
    assert "_fixed_heun(T0, hnom" in code       # the batch calls its own


def test_only_functions_above_the_cut_are_pasted():
    with pytest.raises(ValueError, match="below its cut"):
        templates.body("fixed_step_loops", "_fixed_NAME")
    with pytest.raises(ValueError, match="defines no _stage_rk5"):
        templates.body("fixed_step_loops", "_stage_rk5")
    with pytest.raises(ValueError, match="calls _stage_NAME 0 times"):
        templates.method_text("metric_steps", "rk4")
