"""An example plugin package for bt-exec: leaves of its own, registered through an entry point.

``pip install -e examples/payload`` and ``bt-exec leaves`` lists them; ``examples/payload/trees/delivery.yaml``
flies them. See README, "Your own leaves".
"""

from bt_exec_payload.payload_release import PayloadRelease
from bt_exec_payload.wait_for_input import WaitForInput

LEAVES = (PayloadRelease, WaitForInput)

__all__ = ["LEAVES", "PayloadRelease", "WaitForInput"]
