"""``dynamics.regime``, the documented path of :mod:`dynamics.physics.regime`: the same module."""

import sys

from .physics import regime

sys.modules[__name__] = regime
