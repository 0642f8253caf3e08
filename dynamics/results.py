"""``dynamics.results``, the documented path of :mod:`dynamics.physics.results`: the same module."""

import sys

from .physics import results

sys.modules[__name__] = results
