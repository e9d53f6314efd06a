"""mplib: motion-primitive planning for agile ground vehicles.

The top-level package stays import-light (no CasADi, no matplotlib) so that the
runtime reader in :mod:`mplib.library` loads with numpy and h5py only.
"""

__version__ = "0.1.0"
