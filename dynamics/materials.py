"""``dynamics.materials``, the documented path of :mod:`dynamics.physics.materials`: the same
module."""

import sys

from .physics import materials

sys.modules[__name__] = materials
