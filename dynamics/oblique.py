"""``dynamics.oblique``, the documented path of :mod:`dynamics.physics.oblique`: the same module."""

import sys

from .physics import oblique

sys.modules[__name__] = oblique
