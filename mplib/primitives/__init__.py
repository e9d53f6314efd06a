"""Motion primitives: trims, maneuvers and the parameterized clothoid lane change."""

import math

DRIFT_SIDESLIP_RAD = math.radians(5.0)
"""The least body sideslip |β| of a drift [rad] (5°): a drift trim has it (with ψ̇·β < 0), a
run's ``drift_time_s`` counts the time with it, and the pictures pick drifts by it."""
