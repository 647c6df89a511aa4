"""The framework under the paper's blocks (no numba, no paper).

The block contract (:mod:`.contract`), diagram ordering, argument and
number checks, the simulation settings and the fixed-step solvers, the
switch functions and their locking, and the translation of blocks users
write (``ct.nlsys``, :func:`.equation.equation_block`) into the contract's
kernels, with their switches found (:mod:`.discontinuities`).
"""
