"""Control: the Kanayama tracker, joystick mapping and simulated user impairments."""

from .impairments import (
    IMPAIRMENTS,
    Chain,
    FilterOutput,
    JoystickFilter,
    LeftWeakSignal,
    NoImpairment,
    ReactionLag,
    ReducedRange,
    RightWeakSignal,
    Tremor,
    WhiteNoise,
    make_impairment,
)
from .joystick import JoystickReading, axes_to_command, command_to_axes, joystick_direction, read_axes
from .tracking import KanayamaTracker, kanayama, tracking_errors

__all__ = [
    "IMPAIRMENTS",
    "Chain",
    "FilterOutput",
    "JoystickFilter",
    "JoystickReading",
    "KanayamaTracker",
    "LeftWeakSignal",
    "NoImpairment",
    "ReactionLag",
    "ReducedRange",
    "RightWeakSignal",
    "Tremor",
    "WhiteNoise",
    "axes_to_command",
    "command_to_axes",
    "joystick_direction",
    "kanayama",
    "make_impairment",
    "read_axes",
    "tracking_errors",
]
