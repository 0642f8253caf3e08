"""Co-simulation FMU of the jkr-impact model (FMI 2.0/3.0), built from C sources in this package.

Not built yet: see the project's FMU issue. The physics it will share with :mod:`dynamics` is
documented in docs/physics.md.
"""
