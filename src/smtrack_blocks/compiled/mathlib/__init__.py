"""The transcendental functions of every compiled kernel: call-free
``tanh``, ``exp``, ``sin`` and ``cos`` (:mod:`.vmath`, on :mod:`.fma`),
and the table that puts them in place of ``math``'s and numpy's
(:mod:`.kernel_math`)."""
