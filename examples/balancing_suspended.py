"""The suspended-arm test of thesis 4.3 in MuJoCo: unbalanced vs balanced by reconfiguration.

Run: python examples/balancing_suspended.py [OUT_DIR]   (needs `pip install mujoco`)
"""

import sys

from robomech.balancing.config import preset
from robomech.balancing.suspended import run_suspended, write_suspended

cfg = preset("suspended", None)
res = run_suspended(cfg)
print(res.text())
if len(sys.argv) > 1:
    for f in write_suspended(res, sys.argv[1], {}):
        print("wrote", f)
