"""Writes models/puma560.sdf, the nominal PUMA 560, from drake_osc/station/puma560.py.

Run from the repository root:  python models/make_puma560_sdf.py
tests/test_models.py checks that the committed file equals this output.
"""

import os

from drake_osc.station.models import puma560_sdf

if __name__ == "__main__":
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "puma560.sdf")
    with open(path, "w") as f:
        f.write(puma560_sdf())
    print(f"wrote {path}")
