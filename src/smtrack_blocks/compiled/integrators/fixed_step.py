"""Integrators of the fused kernel (source text, appended to it, from the
template ``templates/fixed_step_loops.py``).

Fixed step (``rk4``, ``heun``, ``euler``) repeat the arithmetic of
:mod:`smtrack_blocks.framework.fixed_step_solvers` operation for operation -- the same stage
times ``t + 0.5 * h``, the same step times ``t0 + k h`` (the last clipped
to the end), the same sums in the same order -- so that a sign-switched run
follows the python-control engine's run as closely as floating point
allows.  The outputs at a grid point come from the first stage of the step
that starts there (the same ``(t, x)``), so recording costs no extra call.

A fixed step leaves every switch unlocked (its mode slot NaN: ``sign`` is
computed at every evaluation), so each crossing of a switch's signal falls
on the step grid.  The adaptive methods, which locate the crossings, are in
:mod:`.c_library`.

Every integrator stores states/outputs at the requested times
(``store``) and/or feeds them to the metric accumulator (``metric``), and
returns False as soon as the state is not finite (the remaining rows are
NaN).
"""

from __future__ import annotations

from ...framework.numerics import ADAPTIVE_METHODS, FIXED_METHODS
from .. import templates

__all__ = ["SOURCE", "EVENTS_SOURCE", "FIXED", "ADAPTIVE", "DISCRETE"]

FIXED = FIXED_METHODS
# the map of a discrete-time diagram (not a method a user picks)
DISCRETE = "discrete"
ADAPTIVE = ADAPTIVE_METHODS

# the template's text per method: its _stage_<method>'s body pasted into
# _fixed_<method>, and _batch_<method>
SOURCE = "\n".join("\n" + templates.method_text("fixed_step_loops", name)
                   for name in (*FIXED, DISCRETE))

# for a diagram with FMU events: ``_events_<method>``, the same steps cut
# at the events (templates/fixed_step_events.py), and what they share; the
# steps call the field through _fx_field, which inlines the diagram once
EVENTS_SOURCE = "\n".join(
    ["\n" + templates.text("fixed_step_event_helpers")]
    + ["\n" + templates.method_text("fixed_step_events", name,
                                    stages="fixed_step_loops")
       .replace("_eval_dx(", "_fx_field(") for name in FIXED])
