r"""The stable JKR branch in dimensionless form, parametrised by s = sqrt(a/A).

Pick any contact-radius scale A > 0 and write a = A·s², alpha = alpha0·α̃, Fn = F0·F̃ with

    alpha0 = A²/R*,    F0 = E*·A³/R*,    kappa = sqrt(pi·gamma·R*² / (E*·A³)).

Then the force law (8.97) and the approach (8.102) become polynomials in s,

    F̃(s) = (4/3)·s⁶ − 4·kappa·s³,        α̃(s) = s⁴ − 2·kappa·s,

and the potential energy along the branch, Ũ(s) = ∫ F̃ dα̃ (the integrand of 8.114–8.115), is

    Ũ(s) = (8/15)·s¹⁰ − (8/3)·kappa·s⁷ + 2·kappa²·s⁴.

With A = (pi·gamma·R*²/E*)^(1/3) (the *JKR scale*) kappa = 1; kappa = 0 is Hertz. The special
points of the branch are the cube roots of simple multiples of kappa:

    ======================  =================  ===============================
    point                   s³                 seed
    ======================  =================  ===============================
    end of branch, alpha_s  kappa/2            8.110, 8.117 (dα̃/ds = 0)
    pull-off, Fn = -Fc      3·kappa/2          8.106, 8.107 (dF̃/ds = 0)
    contact at alpha = 0    2·kappa            8.116 (Fn = -(8/9)·Fc)
    zero load               3·kappa            8.103
    ======================  =================  ===============================

Nothing here has a square root or a division: every function is smooth for every real s, so an
integrator that steps past an event surface sees finite values, never NaN. The functions accept
numpy and JAX arrays alike.
"""

from __future__ import annotations

#: s³/kappa at the named points of the branch (see the table above).
CUBE_RATIO = {"alpha_s": 0.5, "pull_off": 1.5, "contact": 2.0, "zero_load": 3.0}


def point(name: str, kappa):
    """s at a named point of the branch: ``(CUBE_RATIO[name]·kappa)^(1/3)``."""
    return (CUBE_RATIO[name] * kappa) ** (1.0 / 3.0)


def force(s, kappa):
    """F̃(s) = (4/3)s⁶ − 4κs³: the dimensionless JKR force (8.97), positive in compression."""
    s3 = s * s * s
    return s3 * (4.0 / 3.0 * s3 - 4.0 * kappa)


def approach(s, kappa):
    """α̃(s) = s⁴ − 2κs: the dimensionless approach (8.102)."""
    return s * (s * s * s - 2.0 * kappa)


def approach_slope(s, kappa):
    """dα̃/ds = 4s³ − 2κ; zero at the end of the stable branch, alpha_s."""
    return 4.0 * s * s * s - 2.0 * kappa


def potential(s, kappa):
    """Ũ(s) = ∫ F̃ dα̃ = (8/15)s¹⁰ − (8/3)κs⁷ + 2κ²s⁴ (so that dŨ/ds = F̃·dα̃/ds)."""
    s3 = s * s * s
    return s3 * s * (8.0 / 15.0 * s3 * s3 - 8.0 / 3.0 * kappa * s3 + 2.0 * kappa * kappa)
