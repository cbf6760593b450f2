"""Regenerate the built-in table ``skautomata/datasets/data/orchard_signals.csv.gz``.

Simulates the tours of ``skautomata.perception._signal_table.TABLE_TOURS`` and
computes their five perception signals. Takes a minute or two on one core.

    python benchmarks/make_signal_table.py [--out PATH] [--n-jobs N]
"""

import argparse
import time

from skautomata.perception import write_signal_table
from skautomata.perception._signal_table import TABLE_PATH


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(TABLE_PATH))
    parser.add_argument("--n-jobs", type=int, default=None)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    path = write_signal_table(args.out, n_jobs=args.n_jobs, verbose=True)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB) "
          f"in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
