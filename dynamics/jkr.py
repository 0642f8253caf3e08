"""``dynamics.jkr``, the documented path of :mod:`dynamics.physics.jkr`: the same module."""

import sys

from .physics import jkr

sys.modules[__name__] = jkr
