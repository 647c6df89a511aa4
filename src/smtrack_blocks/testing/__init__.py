"""Step-response specs for tests and CI: :func:`assert_step_response`
and the pytest plugin (:mod:`.pytest_plugin`: a fixture of the same name,
``--smtrack-cache-dir``, and the session's compile report)."""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "step_specs": ["assert_step_response", "SPEC_FIGURES", "Verdict"],
})
