"""The paper's blocks as python-control systems (see :mod:`smtrack_blocks.framework.contract`)."""

from .limits import actuator_saturation, speed_limit
from .filter import lowpass_filter
from .plant import point_mass_plant
from .potential import distance, potential_gradient
from .pursuers import kinematic_law, kinematic_pursuer
from .rates import multirate_block, sampled_interconnect, sampled_loop
from .sampled import sampled_block
from .smc import smc_law
from .super_twisting import super_twisting
from .surface import sliding_surface
from .switching import switching_block
from .targets import (constant_velocity_target, function_target, paper_target,
                      random_target, sinusoidal_target)

__all__ = [
    "lowpass_filter", "point_mass_plant", "distance", "potential_gradient",
    "kinematic_law", "kinematic_pursuer", "smc_law", "sliding_surface",
    "switching_block", "constant_velocity_target", "function_target",
    "paper_target", "random_target", "sinusoidal_target", "sampled_block",
    "sampled_loop", "multirate_block", "sampled_interconnect",
    "actuator_saturation", "speed_limit", "super_twisting",
]
