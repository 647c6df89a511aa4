"""Discontinuities in a user's block functions, declared as switches.

:func:`locate` reads the statements of a block function written the way
python-control users write them (a ``ct.nlsys`` function, an
:func:`~smtrack_blocks.equation_block`) and finds where it switches on a
signal: ``np.sign``, ``abs``/``np.abs``/``np.fabs``, ``min``/``max``,
``np.minimum``/``np.maximum``, ``np.clip``, ``math.copysign``,
``np.heaviside``, the comparisons ``<``, ``<=``, ``>``, ``>=`` (alone, in
``and``/``or``/``not``, in ``np.where``, in ``a if c else b`` and in an
``if`` statement whose branches assign names or return).  Each becomes a
call of :mod:`smtrack_blocks.framework.locked` with the mode slot of its switch, and
its switching function is declared: an input element ``u[i]`` is a switch
on that input; any other expression is a *surface* of the block, computed
by a second kernel that writes it into an array.  An ``if`` on a signal is
computed as both branches blended by the indicator of its condition, so
that a sliding mode takes Filippov's combination of the two.

A signal is ``t``, ``x``, ``u`` and whatever is computed from them;
parameters and constants are not.  What switches on a signal but cannot be
locked (``np.floor``, ``round``, ``int``, ``%``, ``//``, ``==``, an index
computed from a signal, ``np.interp``, a discontinuity inside a loop, a
helper function that switches on its arguments, an ``if`` that does more
than assign or return) is listed in :attr:`Located.undeclared`: the engine
then integrates across it as a plain adaptive solver does, and says so.
"""

from .declarations import declare_switches
from .layout import ModeReads, switch_layout
from .statements import locate
from .syntax import (HELPERS, INPUT_MODE, MODE, PARAM, SURFACES, Located,
                     continuous, surfaces_statements)

__all__ = ["Located", "locate", "HELPERS", "MODE", "INPUT_MODE",
           "SURFACES", "PARAM", "surfaces_statements", "declare_switches",
           "continuous", "switch_layout", "ModeReads"]
