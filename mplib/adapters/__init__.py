"""Adapters to other ecosystems (CommonRoad, Nav2), at the edge of mplib.

Nothing in the core imports this package; each adapter imports its optional dependencies
(``pip install mplib-agile[commonroad]``) when it is used and says in one line what is missing.
"""
