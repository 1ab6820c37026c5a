"""easdst: energy-aware scheduling of light-harvesting robot swarms."""

from easdst.paths import point_numba_cache

point_numba_cache()  # numba's cache under the one easdst cache folder, not in the checkout

__version__ = "0.1.0"
