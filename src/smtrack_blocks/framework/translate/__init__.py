"""Users' block functions as contract kernels, without numba.

:mod:`.nlsys` reads a ``ct.nlsys``'s functions (their ``params`` reads,
their switches) into a :class:`~smtrack_blocks.framework.contract.BlockDefinition`;
:mod:`.direct_kernels` makes a function that returns its vector into a
kernel that writes it.  Both are syntax-tree work: the compiled engine
(:mod:`smtrack_blocks.compiled`) compiles what they make.
"""
