"""The paper's comparison (Sec. 4.2, Fig. 13-15): a thin entry point.

Same as the console script ``skautomata benchmark``; every option passes
through, e.g.::

    python benchmarks/bench_comparison.py --quick --out report
    python benchmarks/bench_comparison.py --data log.csv --target zone --sequence tour
"""

import sys

from skautomata.cli import main

if __name__ == "__main__":
    sys.exit(main(["benchmark", *sys.argv[1:]]))
