"""``dynamics.hamaker``, the documented path of :mod:`dynamics.physics.hamaker`: the same module."""

import sys

from .physics import hamaker

sys.modules[__name__] = hamaker
