"""Run one paper case in the closed loop and print the host's decisions over time.

    python examples/run_case.py case1 --style aggressive
    python examples/run_case.py case3 --style V2=aggressive --style V4=normal
"""

import argparse
import sys

from stackelberg_env.cli import main

OBSTACLE = {"case1": "V2", "case2": "V1", "case3": "V2"}

if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("case", choices=sorted(OBSTACLE))
    p.add_argument("--style", action="append", default=[], help="STYLE for the case's obstacle vehicle, or NAME=STYLE")
    a = p.parse_args()
    styles = [s if "=" in s else f"{OBSTACLE[a.case]}={s}" for s in a.style]
    sys.exit(main(["run", a.case] + [x for s in styles for x in ("--style", s)]))
