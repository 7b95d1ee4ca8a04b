"""Enskog-Boltzmann theory of a needle in a thermal point bath with a Gaussian ansatz
(Viot & Talbot, PRE 69, 2004, eqs 14-17), and the shared scene and result types."""

from theory.result import VERSION, Cost, Estimate, Provenance
from theory.scene import InputError, Scene

__version__ = VERSION
__all__ = ["Scene", "InputError", "Estimate", "Cost", "Provenance", "VERSION"]
