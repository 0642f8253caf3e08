"""``dynamics.damping``, the documented path of :mod:`dynamics.physics.damping`: the same module."""

import sys

from .physics import damping

sys.modules[__name__] = damping
