"""The simulation front doors: :func:`~.runs.simulate` (one run),
:func:`~.batches.simulate_batch` (many), :func:`~.step_responses.step_response`
and :func:`~.step_responses.step_info`,
and the choice of engine that ``engine='auto'`` makes
(:mod:`.engine_choice`)."""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "runs": ["simulate", "DEFAULT_DT"],
    "batches": ["simulate_batch"],
    "batch_results": ["BatchTrajectories"],
    "step_responses": ["step_response", "step_info"],
    "engine_choice": ["choose_engine", "EngineFallbackWarning"],
})
