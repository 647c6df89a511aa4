"""The compiled engine's tests need numba (extra ``fast``); the loops they
share are the suite's (``tests/conftest.py``)."""

import pytest

pytest.importorskip("numba")
