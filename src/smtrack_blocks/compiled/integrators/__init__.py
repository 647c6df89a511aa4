"""One run's integrators: the adaptive methods' C library and its binding
(:mod:`.c_library`), the fixed-step methods' templates (:mod:`.fixed_step`)
and the figures accumulated while they step (:mod:`.metric_accumulators`)."""
