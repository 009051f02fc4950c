"""The screw systems of Nagaoka (2011): the Screw Drive Rover's traction and the screw drill's torque.

* :mod:`dynamics.screw.rover`: one screw unit and the dual-unit rover on the
  surface, conventional (section 3.4) or synthetic (section 3.5) model.
* :mod:`dynamics.screw.drill`: torque and thrust of a conical screw drilling
  down, with the cavity-expansion soil pressure of :mod:`dynamics.screw.cavity`
  (section 5.5).
* :mod:`dynamics.screw.depth_limit`: Rankine skin friction on a borer, the
  propulsive depth limit (section 5.3).

Parameters: :mod:`dynamics.screw.params`; presets with sources:
:mod:`dynamics.screw.presets`. Readings of the garbled equations: docs/screw.md.
"""
