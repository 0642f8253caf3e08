"""``python -m dynamics.shipped``: writes the shipped traces anew (:mod:`dynamics.engine.ship`)."""

from .engine.ship import main

if __name__ == "__main__":
    main()
