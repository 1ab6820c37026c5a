"""easdst: energy-aware scheduling of light-harvesting robot swarms."""

__version__ = "0.1.0"
