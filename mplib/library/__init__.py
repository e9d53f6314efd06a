"""The versioned HDF5 library file: trims, maneuvers and planning data of one vehicle.

Imports numpy and h5py only, so the light runtime can load libraries quickly. The format is
documented in ``docs/library-format.md``.
"""

from mplib.library.reader import Library, ManeuverRecord, TrimRecord, read_library
from mplib.library.schema import SCHEMA_VERSION, config_hash
from mplib.library.writer import (
    atomic_hdf5,
    atomic_update,
    atomic_write,
    check_replaceable,
    write_group_dict,
    write_library,
    write_maneuver,
    write_root,
    write_trim,
)

__all__ = [
    "SCHEMA_VERSION",
    "Library",
    "ManeuverRecord",
    "TrimRecord",
    "atomic_hdf5",
    "atomic_update",
    "atomic_write",
    "check_replaceable",
    "config_hash",
    "read_library",
    "write_group_dict",
    "write_library",
    "write_maneuver",
    "write_root",
    "write_trim",
]
