"""jkr-impact: time-domain head-on impact of adhesive elastic spheres on the JKR branch."""

import jax

# float64 everywhere: set before any JAX array is made (float32 stalls errors near 1e-7).
jax.config.update("jax_enable_x64", True)
