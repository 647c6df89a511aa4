"""smtrack_blocks: sliding-mode target pursuit as python-control blocks.

Blocks, loops, gains and scenarios of "Target tracking using artificial
potentials and sliding mode control"; equation numbers are the paper's.

Every name is imported on first use (``sb.simulate`` imports the
simulation front door; ``sb.fmu_block`` the FMU import, which needs the
extra ``fmu``), so that ``import smtrack_blocks`` and the command line's
``--help`` cost next to nothing.
"""

import lazy_loader as _lazy

__version__ = "0.1.0"

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submodules=["arguments", "blocks", "checks", "compiled", "contract",
                "diagram", "discontinuities", "enclosing", "engine_choice",
                "equation", "errors", "examples", "exact", "locked",
                "fmu", "gains", "loops", "metrics", "numerics", "plotting",
                "obstacle_fields", "potential_functions", "report",
                "reproduce", "responses",
                "scenarios", "simulation", "solvers", "studies", "sweep",
                "switch_functions"],
    submod_attrs={
        "blocks": [
            "lowpass_filter", "point_mass_plant", "distance",
            "potential_gradient", "kinematic_law", "kinematic_pursuer",
            "smc_law", "sliding_surface", "switching_block",
            "constant_velocity_target", "function_target", "paper_target",
            "random_target", "sinusoidal_target", "sampled_block",
            "sampled_loop", "multirate_block", "sampled_interconnect",
            "actuator_saturation", "speed_limit", "super_twisting"],
        "contract": ["BlockDefinition", "BlockSystem", "ParamSpec"],
        "diagram": ["ordered"],
        "loops": ["dynamic_loop", "initial_state", "kinematic_loop"],
        "enclosing": ["enclosing_loop"],
        "scenarios": ["Scenario"],
        "simulation": ["simulate"],
        "engine_choice": ["choose_engine", "EngineFallbackWarning"],
        "responses": ["step_response"],
        "equation": ["equation_block"],
        "compiled": ["compile", "simulate_batch"],
        "fmu": ["fmu_block"],
        "sweep": ["robustness"],
    })

# Modules renamed so that no two share a name (blocks.switching is the
# block, switch_functions the functions): the old names still answer.
_RENAMED = {"switching": "switch_functions",
            "potentials": "potential_functions",
            "environments": "obstacle_fields"}
_lazy_getattr = __getattr__


def __getattr__(name):
    if name in _RENAMED:
        import warnings

        warnings.warn(f"smtrack_blocks.{name} is now smtrack_blocks."
                      f"{_RENAMED[name]}", DeprecationWarning, stacklevel=2)
        return _lazy_getattr(_RENAMED[name])
    return _lazy_getattr(name)
