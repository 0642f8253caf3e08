"""Damped JKR impacts of the default pair: e_n(v) for several damping coefficients against the
elastic closed form, and the energy budget of one damped impact (LAMMPS's viscoelastic model).

Run: .venv/bin/python examples/damping_figures.py [OUT_DIR]   (docs/ holds the figures it drew)
"""

import sys
from pathlib import Path

import numpy as np

from dynamics import Damping, simulate_impact
from dynamics.app.figures import energy_budget, restitution_with_damping
from dynamics.bench.benchmark import default_pair
from dynamics.physics import jkr
from dynamics.physics.damping import eta_for_beta
from dynamics.simulation.sticking import restitution_curves

out = Path(sys.argv[1] if len(sys.argv) > 1 else "damping-figures")
out.mkdir(parents=True, exist_ok=True)
pair, rule, model = default_pair(), "alpha_s", "viscoelastic"
v_s = float(jkr.sticking_velocity(pair, rule))
# the eta_n for which c~ = s^2 at 3 v_s (dynamics.physics.damping), and fractions of it
unit = eta_for_beta(model, 1.0, pair.R_eff, pair.E_eff, pair.m_eff, pair.gamma, 3.0 * v_s)
dampings = {
    f"eta_n = {b * unit:.3g} 1/(m s)": Damping(model, b * unit) for b in (0.0, 0.02, 0.05, 0.1, 0.2)
}
speeds = v_s * np.geomspace(1.0005, 100.0, 60)
curves = restitution_curves(pair, dampings, speeds, rule)
for label, (_, e_n, v_damped) in curves.items():
    print(
        f"{label}: v_s = {v_damped:.6g} m/s = {v_damped / v_s:.5f} elastic v_s; "
        f"e_n(10 v_s) = {np.interp(10 * v_s, speeds, e_n):.5f}"
    )
restitution_with_damping(pair, curves, rule, out / "damping_restitution.png")
r = simulate_impact(
    pair, 2.0 * v_s, separation=rule, trajectory=True, damping=Damping(model, 0.1 * unit)
)
print(
    f"v = 2 v_s, {r.damping} eta_n = {r.eta_n:.4g}: e_n = {r.e_n:.6f}, "
    f"W_branch = {r.W_branch:.4e} J, W_damping = {r.W_damping:.4e} J, "
    f"residual = {r.energy_residual / r.kinetic_energy:.1e} KE"
)
energy_budget(r, out / "damping_energy.png")
print("wrote", out / "damping_restitution.png", out / "damping_energy.png")
