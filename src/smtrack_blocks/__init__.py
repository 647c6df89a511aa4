"""smtrack_blocks: sliding-mode target pursuit as python-control blocks.

Blocks, loops, gains and scenarios of "Target tracking using artificial
potentials and sliding mode control"; equation numbers are the paper's.

Every name is imported on first use (``sb.simulate`` imports the
simulation front door; ``sb.fmu_block`` the FMU import, which needs the
extra ``fmu``), so that ``import smtrack_blocks`` and the command line's
``--help`` cost next to nothing.  The package's layers, bottom up:
``errors``, ``framework``, ``blocks``, ``metrics``, ``compiled``,
``simulation``, ``paper``, then ``fmu``, ``sweep``, ``studies`` and
``cli`` on top.  The modules users reach for have short names here
(``sb.loops`` is :mod:`smtrack_blocks.paper.loops`).
"""

import importlib as _importlib

import lazy_loader as _lazy

__version__ = "0.1.0"

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submodules=["blocks", "cli", "compiled", "errors", "explorer", "fmu",
                "framework",
                "metrics", "paper", "simulation", "studies", "sweep",
                "testing"],
    submod_attrs={
        "blocks": [
            "lowpass_filter", "point_mass_plant", "distance",
            "potential_gradient", "kinematic_law", "kinematic_pursuer",
            "smc_law", "sliding_surface", "switching_block",
            "constant_velocity_target", "function_target", "paper_target",
            "random_target", "sinusoidal_target", "sampled_block",
            "sampled_loop", "multirate_block", "sampled_interconnect",
            "actuator_saturation", "speed_limit", "super_twisting"],
        "framework.contract": ["BlockDefinition", "BlockSystem", "ParamSpec"],
        "framework.diagram": ["ordered"],
        "framework.equation": ["equation_block"],
        "paper.loops": ["dynamic_loop", "initial_state", "kinematic_loop"],
        "paper.enclosing": ["enclosing_loop"],
        "paper.scenarios": ["Scenario"],
        "simulation.runs": ["simulate"],
        "simulation.batches": ["simulate_batch"],
        "simulation.engine_choice": ["choose_engine",
                                     "EngineFallbackWarning"],
        "simulation.step_responses": ["step_response", "step_info"],
        "compiled.engine": ["compile"],
        "explorer": ["explore", "Explorer"],
        "fmu": ["fmu_block"],
        "sweep": ["robustness"],
    })

# short names of the modules users reach for -> where they live
_MODULES = {
    "arguments": "framework.arguments", "checks": "framework.checks",
    "contract": "framework.contract", "diagram": "framework.diagram",
    "discontinuities": "framework.discontinuities",
    "equation": "framework.equation", "locked": "framework.locked",
    "numerics": "framework.numerics",
    "solvers": "framework.fixed_step_solvers",
    "switch_functions": "framework.switch_functions",
    "switchlog": "framework.switchlog", "translate": "framework.translate",
    "gains": "blocks.gains", "obstacle_fields": "blocks.obstacle_fields",
    "potential_functions": "blocks.potential_functions",
    "engine_choice": "simulation.engine_choice",
    "exact": "simulation.exact", "responses": "simulation.step_responses",
    "enclosing": "paper.enclosing", "examples": "paper.examples",
    "loops": "paper.loops", "plotting": "paper.plotting",
    "report": "paper.report", "reproduce": "paper.reproduce",
    "scenarios": "paper.scenarios", "warmup": "paper.warmup",
}
# modules renamed so that no two share a name: the old names still answer
_RENAMED = {"switching": "switch_functions",
            "potentials": "potential_functions",
            "environments": "obstacle_fields"}
__all__ = sorted({*__all__, *_MODULES})
_lazy_getattr = __getattr__


def __getattr__(name):
    if name in _RENAMED:
        import warnings

        warnings.warn(f"smtrack_blocks.{name} is now smtrack_blocks."
                      f"{_RENAMED[name]}", DeprecationWarning, stacklevel=2)
        name = _RENAMED[name]
    if name in _MODULES:
        module = _importlib.import_module(f"{__name__}.{_MODULES[name]}")
        globals()[name] = module
        return module
    return _lazy_getattr(name)


def __dir__():
    return __all__
