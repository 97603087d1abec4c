"""The layout of the state vector used everywhere (planner, simulator, checks, CSV): pose and body velocity."""

#: Names of the state components, in order (units: m, m, rad, m/s, m/s, rad/s).
STATE_NAMES = ("x", "y", "phi", "vx_body", "vy_body", "omega")
#: Number of state components.
STATE_DIM = len(STATE_NAMES)
#: The pose ``(x, y, phi)`` inside a state vector.
POSE = slice(0, 3)
#: The position ``(x, y)`` inside a state vector.
POSITION = slice(0, 2)
#: Index of the heading ``phi`` inside a state vector.
HEADING = 2
#: The body-frame velocity ``(vx_body, vy_body, omega)`` inside a state vector.
TWIST = slice(3, 6)

__all__ = ["HEADING", "POSE", "POSITION", "STATE_DIM", "STATE_NAMES", "TWIST"]
