"""Motion primitives: trims, maneuvers and the parameterized clothoid lane change."""
