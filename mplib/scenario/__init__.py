"""Scenario files (``docs/scenarios.md``): the schema, loading, and the world they describe.

A scenario composes the layers below it: the planning problem (road, obstacles, target,
grid, costs), the NMPC's settings and the closed loop's; it is read by the pipeline, the
commands and the pictures.
"""
