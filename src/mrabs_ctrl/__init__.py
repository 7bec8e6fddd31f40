"""mrabs_ctrl: control design for anti-lock braking with a magnetorheological brake."""

from .controllers import Controller, make_controller, register_controller
from .design import Design, DesignError, load_design
from .simulate import SimResult, SimulationError, simulate, simulate_batch
from .tyre import ROADS, Road, get_road

__version__ = "0.1.0"

__all__ = [
    "ROADS",
    "Controller",
    "Design",
    "DesignError",
    "Road",
    "SimResult",
    "SimulationError",
    "get_road",
    "load_design",
    "make_controller",
    "register_controller",
    "simulate",
    "simulate_batch",
]
