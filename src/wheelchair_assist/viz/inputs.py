"""The person's input to the interactive window, without pygame: gamepad axes, the keyboard's ramp, the
impairment between the person's hand and the joystick, and scripted input for headless runs.

Everything here is pure (numbers in, numbers out), so the window's input handling is tested without a
display. Axes follow DESIGN 2: ``jx`` right positive, ``jy`` forward positive, in [-1, 1].

Script files (``--script FILE``) give the stick over time:

- **YAML** (``.yaml``/``.yml``)::

      mode: hold            # hold (default): each point holds until the next; linear: interpolate
      end: 30.0             # optional (s): when the script ends (default: the last point's time)
      points:               # [t (s), jx, jy], times increasing
        - [0.0, 0.0, 0.0]
        - [0.5, 0.0, 0.8]
        - [9.0, 0.4, 0.6]
      keys:                 # optional: [t (s), key] pressed at t, with the window's key bindings
        - [12.0, "2"]

- **CSV** (``.csv``): rows ``t,jx,jy`` (a header line and ``#`` comments allowed), held until the next.
- **a recording** (``.mcap`` or a bag directory): the person's stick as recorded (before the impairment
  when the file has it, see :mod:`wheelchair_assist.viz.session`), with its live policy and impairment
  switches as actions.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ChairConfig, ConfigError, JoystickConfig, read_yaml, shown
from ..control import JoystickFilter, axes_to_command, read_axes
from ..geometry import FloatArray
from ..sim import UserCommand, axes_for_command, build_impairment

#: Sharing policies the window switches between (keys 1-4).
POLICIES = ("none", "uniform", "proposed", "confidence")
#: Impairments the window cycles through (key I, gamepad Y).
IMPAIRMENT_CYCLE = ("none", "right-weak", "left-weak", "tremor")

#: Key bindings: a key's name (as ``pygame.key.name`` gives it) to an action and its value.
KEY_ACTIONS: dict[str, tuple[str, str]] = {
    "1": ("policy", "none"),
    "2": ("policy", "uniform"),
    "3": ("policy", "proposed"),
    "4": ("policy", "confidence"),
    "i": ("impairment", "next"),
    "space": ("pause", ""),
    "r": ("restart", ""),
    "c": ("layer", "social"),
    "l": ("layer", "laser"),
    "t": ("layer", "tree"),
    "p": ("layer", "path"),
    "g": ("layer", "goals"),
    "h": ("layer", "help"),
    "f": ("view", "follow"),
    "escape": ("quit", ""),
    "q": ("quit", ""),
}
#: The layers the window can hide, all shown at the start.
LAYERS = ("social", "laser", "tree", "path", "goals", "help")


@dataclass(frozen=True)
class Action:
    """Something the person asked for at time ``t`` (s): ``kind`` is policy, impairment, pause, restart,
    layer, view or quit; ``value`` a policy or impairment name, ``next``, or a layer name."""

    t: float
    kind: str
    value: str = ""


def key_action(key: str, t: float) -> Action | None:
    """The action bound to a key name, or None."""
    bound = KEY_ACTIONS.get(key.lower())
    return None if bound is None else Action(t, *bound)


# --------------------------------------------------------------------------------------------------
# gamepad


@dataclass(frozen=True)
class GamepadMapping:
    """Which gamepad axes are the stick, its own dead zone, and the buttons.

    The default is the Logitech F310 (XInput mode, as SDL reports it; DirectInput mode uses the same
    left-stick axes): the left stick is axes 0 (right positive) and 1 (down positive, hence
    ``invert_y``). ``dead_zone`` is radial, in raw axis units, and the range beyond it is rescaled to
    start from zero (the assistant then applies its own ``joystick.dead_zone``): worn sticks rest a few
    percent off centre. Buttons: Start pauses, Back restarts, RB/LB switch the policy, Y the impairment.
    """

    axis_x: int = 0
    axis_y: int = 1
    invert_x: bool = False
    invert_y: bool = True
    dead_zone: float = 0.1
    button_pause: int = 7
    button_restart: int = 6
    button_next_policy: int = 5
    button_prev_policy: int = 4
    button_impairment: int = 3

    def __post_init__(self) -> None:
        for name in ("axis_x", "axis_y", "button_pause", "button_restart", "button_next_policy",
                     "button_prev_policy", "button_impairment"):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{name} must be a whole number >= 0 (an SDL index), got {value!r}", name)
        if self.axis_x == self.axis_y:
            raise ConfigError(f"axis_x and axis_y must differ, both are {self.axis_x}", "axis_y")
        if not (math.isfinite(self.dead_zone) and 0.0 <= self.dead_zone < 1.0):
            raise ConfigError(f"dead_zone must be in [0, 1), got {self.dead_zone!r}", "dead_zone")

    @classmethod
    def from_axes(cls, spec: str, dead_zone: float = 0.1) -> GamepadMapping:
        """From ``"X,Y"`` axis indices, a leading ``-`` inverting one: the F310 default is ``"0,-1"``."""
        parts = [s.strip() for s in spec.split(",")]
        if len(parts) != 2 or not all(p.lstrip("-").isdigit() for p in parts):
            raise ConfigError(f"--axes must be two axis indices 'X,Y' (a leading - inverts), got {spec!r}", "axes")
        (ix, iy) = (int(p.lstrip("-")) for p in parts)
        return cls(ix, iy, parts[0].startswith("-"), parts[1].startswith("-"), dead_zone)

    def button_action(self, button: int, t: float) -> Action | None:
        """The action bound to a gamepad button, or None."""
        table = {
            self.button_pause: Action(t, "pause"),
            self.button_restart: Action(t, "restart"),
            self.button_next_policy: Action(t, "policy", "next"),
            self.button_prev_policy: Action(t, "policy", "previous"),
            self.button_impairment: Action(t, "impairment", "next"),
        }
        return table.get(button)


def radial_dead_zone(jx: float, jy: float, dead_zone: float) -> tuple[float, float]:
    """Deflections inside ``dead_zone`` are rest; outside, ``|j| -> (|j| - dz) / (1 - dz)``, on the unit disc."""
    r = math.hypot(jx, jy)
    if r <= dead_zone:
        return 0.0, 0.0
    scale = min(1.0, (r - dead_zone) / (1.0 - dead_zone)) / r
    return jx * scale, jy * scale


def map_gamepad(raw: Sequence[float], mapping: GamepadMapping) -> tuple[float, float]:
    """``(jx, jy)`` from a gamepad's raw axes (SDL's [-1, 1]); non-finite values read as rest."""
    need = max(mapping.axis_x, mapping.axis_y)
    if len(raw) <= need:
        raise ValueError(f"the gamepad has {len(raw)} axes; the mapping reads axis {need} (see --axes)")
    x, y = float(raw[mapping.axis_x]), float(raw[mapping.axis_y])
    if not (math.isfinite(x) and math.isfinite(y)):
        return 0.0, 0.0
    x = max(-1.0, min(1.0, -x if mapping.invert_x else x))
    y = max(-1.0, min(1.0, -y if mapping.invert_y else y))
    return radial_dead_zone(x, y, mapping.dead_zone)


# --------------------------------------------------------------------------------------------------
# keyboard


@dataclass(frozen=True)
class KeyboardRamp:
    """Arrow keys as a stick that moves smoothly: toward full deflection at ``rise`` (axis units per
    second) while a key is held, back to centre at ``fall`` when released or reversed. With the defaults
    a tap of 0.1 s gives 0.2 and full speed takes 0.5 s; letting go stops the stick in 0.25 s."""

    rise: float = 2.0
    fall: float = 4.0

    def __post_init__(self) -> None:
        for name in ("rise", "fall"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f"{name} must be > 0 (axis units per second), got {v!r}", name)

    def axis(self, value: float, target: float, dt: float) -> float:
        """One axis after ``dt`` s pulled toward ``target`` in [-1, 1]."""
        left = max(0.0, dt)
        if value != 0.0 and (target == 0.0 or value * target < 0.0 or abs(value) > abs(target)):
            # Back toward the centre (or down to a smaller target of the same sign) at the fall rate.
            floor = target if value * target > 0.0 else 0.0
            need = (abs(value) - abs(floor)) / self.fall
            if left <= need:
                return value - math.copysign(self.fall * left, value)
            value, left = floor, left - need
        if target == 0.0 or abs(value) >= abs(target):
            return value
        step = min(self.rise * left, abs(target) - abs(value))
        return value + math.copysign(step, target)

    def update(self, axes: tuple[float, float], keys: tuple[bool, bool, bool, bool], dt: float) -> tuple[float, float]:
        """The stick ``(jx, jy)`` after ``dt`` s with ``keys = (left, right, up, down)`` held."""
        left, right, up, down = keys
        jx = self.axis(axes[0], float(right) - float(left), dt)
        jy = self.axis(axes[1], float(up) - float(down), dt)
        return jx, jy


def on_disc(jx: float, jy: float) -> tuple[float, float]:
    """Axes scaled back onto the unit disc (two keys held make a diagonal of length sqrt 2)."""
    r = math.hypot(jx, jy)
    return (jx / r, jy / r) if r > 1.0 else (jx, jy)


# --------------------------------------------------------------------------------------------------
# the impairment between the hand and the joystick


class ImpairedHand:
    """The person's stick through a simulated impairment, as in the paper: the deflection is read as the
    command the person means, ``(v_int, omega_int)``; the impairment filter turns it into what reaches
    the joystick, ``(v_op, omega_op)``; the axes the assistant gets are those that read as that command.
    With the stick at rest the person has let go: the output is at rest (the filter still steps, so a
    lag keeps its clock). ``effort`` is the filter's (DESIGN 9: exertion is its sum over steps)."""

    def __init__(self, impairment: str, omega_th: float, chair: ChairConfig, joystick: JoystickConfig) -> None:
        self.chair = chair
        self.joystick = joystick
        self.omega_th = omega_th
        self._rng = np.random.default_rng(0)
        self.impairment = impairment
        self.filter: JoystickFilter = build_impairment(impairment, omega_th)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self.filter.reset(rng)

    def set_impairment(self, impairment: str) -> None:
        """Another impairment from now on (reset with the trial's user stream)."""
        self.filter = build_impairment(impairment, self.omega_th)
        self.filter.reset(self._rng)
        self.impairment = impairment

    def apply(self, jx: float, jy: float, dt: float) -> UserCommand:
        reading = read_axes(jx, jy, self.joystick)
        v_int, w_int = axes_to_command(reading.jx, reading.jy, self.chair) if not reading.at_rest else (0.0, 0.0)
        out = self.filter.apply(v_int, w_int, dt)
        if reading.at_rest:
            return UserCommand(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        c = self.chair
        v_op = min(c.v_max, max(c.v_min, out.v))
        w_op = min(c.omega_max, max(-c.omega_max, out.omega))
        ax, ay = axes_for_command(v_op, w_op, c, self.joystick)
        return UserCommand(v_int, w_int, v_op, w_op, ax, ay, float(out.effort))


# --------------------------------------------------------------------------------------------------
# scripts


@dataclass(frozen=True, eq=False)
class JoystickScript:
    """The stick over time: ``t (K,)`` increasing, ``axes (K, 2)``; ``mode`` hold or linear; the script
    ends at ``end`` (s); ``actions`` happen at their times."""

    t: FloatArray
    axes: FloatArray
    mode: str = "hold"
    end: float = 0.0
    actions: tuple[Action, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else ""
        t = np.asarray(self.t, dtype=float).reshape(-1)
        axes = np.asarray(self.axes, dtype=float).reshape(-1, 2)
        if t.size == 0 or axes.shape[0] != t.size:
            raise ConfigError(f"{where}points: need one or more [t, jx, jy] rows", "points")
        if not (np.isfinite(t).all() and np.isfinite(axes).all()):
            raise ConfigError(f"{where}points: values must be finite numbers", "points")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ConfigError(f"{where}points: times must increase strictly", "points")
        if np.abs(axes).max() > 1.0:
            raise ConfigError(f"{where}points: jx and jy must be in [-1, 1]", "points")
        if self.mode not in ("hold", "linear"):
            raise ConfigError(f"{where}mode: must be hold or linear, got {self.mode!r}", "mode")
        end = max(float(self.end), float(t[-1]))
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "end", end)
        object.__setattr__(self, "actions", tuple(sorted(self.actions, key=lambda a: a.t)))

    def axes_at(self, t: float) -> tuple[float, float]:
        """The stick at time ``t`` (s): rest before the first point, the last point after the end."""
        if t < self.t[0]:
            return 0.0, 0.0
        if self.mode == "linear":
            return float(np.interp(t, self.t, self.axes[:, 0])), float(np.interp(t, self.t, self.axes[:, 1]))
        k = int(np.searchsorted(self.t, t + 1e-9, side="right")) - 1
        return float(self.axes[k, 0]), float(self.axes[k, 1])

    def actions_until(self, t: float, done: int) -> tuple[list[Action], int]:
        """The actions after the first ``done`` whose time is at or before ``t``, and the new count."""
        out = []
        while done < len(self.actions) and self.actions[done].t <= t + 1e-9:
            out.append(self.actions[done])
            done += 1
        return out, done


def _number(value: object, where: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where}: {key}: expected a number, got {shown(value)}", key)
    return float(value)


def _yaml_script(path: Path) -> JoystickScript:
    where = str(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: a script is a mapping with points: [[t, jx, jy], ...]")
    allowed = ("mode", "end", "points", "keys")
    for key in data:
        if key not in allowed:
            import difflib

            hint = difflib.get_close_matches(key if isinstance(key, str) else "", allowed, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            name = key if isinstance(key, str) else shown(key)
            raise ConfigError(f"{where}: {name}: unknown key{extra}; known: {', '.join(allowed)}", name)
    points = data.get("points")
    if not isinstance(points, list) or not points:
        raise ConfigError(f"{where}: points: required, a list of [t, jx, jy]", "points")
    rows = []
    for i, p in enumerate(points):
        if not isinstance(p, list) or len(p) != 3:
            raise ConfigError(f"{where}: points[{i}]: expected [t, jx, jy], got {shown(p)}", f"points[{i}]")
        rows.append([_number(v, where, f"points[{i}]") for v in p])
    actions = []
    for i, k in enumerate(data.get("keys") or []):
        if not isinstance(k, list) or len(k) != 2:
            raise ConfigError(f"{where}: keys[{i}]: expected [t, key], got {shown(k)}", f"keys[{i}]")
        t = _number(k[0], where, f"keys[{i}]")
        action = key_action(str(k[1]), t)
        if action is None:
            known = ", ".join(KEY_ACTIONS)
            raise ConfigError(f"{where}: keys[{i}]: no action is bound to key {k[1]!r} (keys: {known})", f"keys[{i}]")
        actions.append(action)
    arr = np.array(rows, dtype=float)
    end = _number(data.get("end", arr[-1, 0]), where, "end")
    mode = data.get("mode", "hold")
    return JoystickScript(arr[:, 0], arr[:, 1:], str(mode), end, tuple(actions), where)


def _csv_script(path: Path) -> JoystickScript:
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read: {exc}") from None
    rows = []
    for n, line in enumerate(csv.reader(text.splitlines()), start=1):
        cells = [c.strip() for c in line]
        if not cells or not cells[0] or cells[0].startswith("#"):
            continue
        if n == 1 and not cells[0].lstrip("-").replace(".", "", 1).isdigit():
            continue  # a header
        if len(cells) != 3:
            raise ConfigError(f"{where}: line {n}: expected t,jx,jy, got {len(cells)} values", f"line {n}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise ConfigError(f"{where}: line {n}: t,jx,jy must be numbers, got {line!r}", f"line {n}") from None
    if not rows:
        raise ConfigError(f"{where}: no t,jx,jy rows", "points")
    arr = np.array(rows, dtype=float)
    return JoystickScript(arr[:, 0], arr[:, 1:], "hold", float(arr[-1, 0]), (), where)


def load_script(path: str | Path) -> JoystickScript:
    """A script from a YAML or CSV file, or from a recording (``.mcap`` or a bag directory)."""
    p = Path(path)
    if p.suffix == ".mcap" or p.is_dir():
        from .session import script_from_recording

        return script_from_recording(p)
    if not p.exists():
        raise ConfigError(f"{p}: no such script file")
    if p.suffix in (".yaml", ".yml"):
        return _yaml_script(p)
    if p.suffix == ".csv":
        return _csv_script(p)
    raise ConfigError(f"{p}: a script is a .yaml, .csv or .mcap file")


__all__ = [
    "IMPAIRMENT_CYCLE",
    "KEY_ACTIONS",
    "LAYERS",
    "POLICIES",
    "Action",
    "GamepadMapping",
    "ImpairedHand",
    "JoystickScript",
    "KeyboardRamp",
    "key_action",
    "load_script",
    "map_gamepad",
    "on_disc",
    "radial_dead_zone",
]
