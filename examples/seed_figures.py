"""The seed's figures for a pair, without time integration: Fig. 8.20 (interaction energy),
8.21 (force–approach), 8.22 (restitution), peeling under a tangential force, and the pressure.

Run: .venv/bin/python examples/seed_figures.py [OUT_DIR]
"""

import sys
from pathlib import Path

import dynamics
from dynamics import Pair, Sphere
from dynamics.app.figures import seed_figures
from dynamics.physics import hamaker, materials, oblique

silica = materials.material("silica")
A = hamaker.hamaker("SiO2", "silica", "vacuum")
pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=hamaker.surface_energy(A))
c = dynamics.jkr_constants(pair)
print(
    f"gamma from Table 8.2 and (8.113): {pair.gamma:.4g} J/m^2; Fc = {c.Fc:.4g} N; "
    f"regime: {dynamics.physics.regime.regime(pair)}"
)
peel = oblique.savkoor_briggs(pair, Fn=0.0, Ft=0.5 * oblique.critical_tangential_force(pair, 0.0))
print(
    "at Fn = 0 and half the critical tangential force the contact shrinks to "
    f"{peel.contact_radius / c.a0:.4f} a0"
)
for path in seed_figures(
    pair, A, "alpha_s", Path(sys.argv[1] if len(sys.argv) > 1 else "seed-figures")
):
    print("wrote", path)
