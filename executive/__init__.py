"""bt-exec: a behaviour-tree mission executive for MAVLink autopilots."""

import importlib
import os
import sys
import types

# pymavlink picks its wire protocol when mavutil is first imported: MAVLink 2.
os.environ.setdefault("MAVLINK20", "1")
# mavutil also loads a default dialect when first imported, "all" unless told; every link speaks ardupilotmega.
os.environ.setdefault("MAVLINK_DIALECT", "ardupilotmega")


def _on_first_use(name: str) -> None:
    """Import ``name`` only when something reads from it.

    mavutil imports three modules the executive never uses: ``mavexpression`` (for recv_match conditions), which
    brings mavextra and numpy (about 15 MB and 0.1 s, more on a Pi), MAVLink 1's ``all`` dialect (for
    PyInstaller), and ``ssl`` (for wss: links; about 4 MB). Each is put in ``sys.modules`` as a stand-in that
    imports the real module the first time one of its attributes is read, so anything that does use them still
    works.
    """
    if name in sys.modules or "pymavlink.mavutil" in sys.modules:  # too late: mavutil has the real one
        return
    stand_in = types.ModuleType(name, f"{name}, imported on first use (executive/__init__.py)")

    def __getattr__(attr: str) -> object:
        if sys.modules.get(name) is stand_in:
            del sys.modules[name]
        real = importlib.import_module(name)
        stand_in.__dict__.update(vars(real))
        return getattr(real, attr)

    stand_in.__getattr__ = __getattr__  # type: ignore[method-assign]
    sys.modules[name] = stand_in


_on_first_use("pymavlink.mavexpression")
_on_first_use("pymavlink.dialects.v10.all")
_on_first_use("ssl")

__version__ = "0.1.0"
