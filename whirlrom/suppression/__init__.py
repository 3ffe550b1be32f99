"""Active whirl suppression: feedback from measured pylon motion to cyclic blade pitch.

A controller is a proper labelled LTI model, a :class:`~whirlrom.hub_model.HubStateSpace`
with inputs the measured signals (``theta``, ``psi``: the pylon angles, rad) and outputs the
propeller's cyclic-pitch inputs (``pitch_1c``, ``pitch_1s``, rad), convention ``u = K(s) y``
added to the plant's inputs (``docs/active_suppression.md``).

Modules
-------
controller
    Building a controller from matrices, its peak gain, and its JSON file.
closed_loop
    Closing the loop with a plant (``CoupledSystem.to_control()``) and the closed-loop modes.
lqg
    LQG design (python-control's ``lqr`` and ``lqe``) and its tuning over several plants.
"""

from __future__ import annotations

from .closed_loop import ClosedLoop, close_loop
from .controller import (
    CONTROLLER_INPUTS,
    CONTROLLER_OUTPUTS,
    controller_state_space,
    load_controller,
    peak_gain,
    save_controller,
)
from .lqg import LQGTuning, lqg_controller, tune_lqg

__all__ = [
    "CONTROLLER_INPUTS",
    "CONTROLLER_OUTPUTS",
    "ClosedLoop",
    "LQGTuning",
    "close_loop",
    "controller_state_space",
    "load_controller",
    "lqg_controller",
    "peak_gain",
    "save_controller",
    "tune_lqg",
]
