"""Studies beyond the paper: each writes ``NAME.json``, its PNGs and a short
``NAME.md`` (``smtrack study NAME``).

``constraints`` (:func:`~.constraints.constraints`): capture against the
pursuer's speed limit.  ``enclose`` (:func:`~.enclose.enclose`): N pursuers
surrounding the paper's target.  ``environments``
(:func:`~.environments.environments`): capture and local minima among
10-30 random obstacles and in corridors.  ``reaching-laws``
(:func:`~.reaching_laws.reaching_laws`): the paper's law with sign, tanh
and saturation beside the super-twisting law.

The studies are imported on first use (the command line lists them
without loading the engine).
"""

import importlib as _importlib
from collections.abc import MutableMapping as _MutableMapping

import lazy_loader as _lazy

# command-line name -> module, which holds the function of its name
_MODULES = {"constraints": "constraints", "enclose": "enclose",
            "environments": "environments", "reaching-laws": "reaching_laws"}


class _Studies(_MutableMapping):
    """Command-line name -> study function, each imported when looked up."""

    def __init__(self):
        self._functions = {}

    def __getitem__(self, name):
        if name not in self._functions:
            module = _MODULES[name]
            self._functions[name] = getattr(_importlib.import_module(
                f"{__name__}.{module}"), module)
        return self._functions[name]

    def __setitem__(self, name, function):
        self._functions[name] = function

    def __delitem__(self, name):
        del self._functions[name]

    def __iter__(self):
        return iter(_MODULES)

    def __len__(self):
        return len(_MODULES)


STUDIES = _Studies()

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    module: [module] for module in _MODULES.values()})
__all__ = [*__all__, "STUDIES"]
