"""``dynamics.cache``, the documented path of :mod:`dynamics.engine.cache`: the same module."""

import sys

from .engine import cache

sys.modules[__name__] = cache
