"""trenchplan physics core: parameters, wheel terramechanics, trench cross-section, rover, terrain.

Pure functions over typed parameters (:mod:`dynamics.params`), written once as
CasADi expressions against :class:`dynamics.branching.Ops` so that the exact
(paper-faithful) and smooth (C2, for IPOPT) variants come from the same code.
SI units; angles in radians. No solver code lives here.
"""

from .branching import EXACT, Ops
from .errors import ParameterError
from .params import DEG, GRAVITY, Rover, Soil, Wheel

__all__ = ["EXACT", "Ops", "ParameterError", "DEG", "GRAVITY", "Rover", "Soil", "Wheel"]
