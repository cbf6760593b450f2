"""First fit + predict in a fresh process with an empty compile cache (<= 3 s).

Run: python benchmarks/bench_cold_start.py [--repeats 3]

Each run starts a new Python process whose numba cache folder
(``NUMBA_CACHE_DIR``) is a new empty directory, imports skautomata, and fits
and predicts the README's first model (quantiser + automaton with the
defaults, ``output_weight="auto"``) on 2,000 rows. It prints the import
time, the fit and predict times, the compiled functions, and the same fit +
predict in a second process that finds the cache filled by the first (warm).
For scale it also times a scikit-learn RBF SVC fit + predict on the same rows
in the same kind of fresh process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

_CHILD = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
from sklearn.pipeline import make_pipeline
{imports}
t1 = time.perf_counter()
X, y = make_quantisation_demo(3000, random_state=0)
model = {model}
model.fit(X[:2000], y[:2000])
t2 = time.perf_counter()
model.predict_proba(X[2000:])
t3 = time.perf_counter()
print(json.dumps({{"import": t1 - t0, "fit": t2 - t1, "predict": t3 - t2}}))
"""

_OURS = dict(imports="from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier\n"
                     "from skautomata.datasets import make_quantisation_demo",
             model="make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier())")
_SVC = dict(imports="from sklearn.svm import SVC\n"
                    "from sklearn.preprocessing import StandardScaler\n"
                    "from skautomata.datasets import make_quantisation_demo",
            model="make_pipeline(StandardScaler(), SVC(probability=True))")


def run_child(spec, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", _CHILD.format(**spec)], env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def n_cached(cache_dir):
    return sum(name.endswith(".nbi") for _, _, files in os.walk(cache_dir) for name in files)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    print("fresh process, empty numba cache: import / fit / predict (s); then warm")
    colds, warms = [], []
    for i in range(args.repeats):
        with tempfile.TemporaryDirectory() as cache:
            cold = run_child(_OURS, cache)
            functions = n_cached(cache)
            warm = run_child(_OURS, cache)
        svc = run_child(_SVC, tempfile.gettempdir())
        first, again = cold["fit"] + cold["predict"], warm["fit"] + warm["predict"]
        colds.append(first)
        warms.append(again)
        print(f"  run {i + 1}: cold import {cold['import']:.2f} fit {cold['fit']:.2f} predict "
              f"{cold['predict']:.2f} -> fit + predict {first:.2f} s ({functions} compiled "
              f"functions cached);  warm {again:.2f} s;  "
              f"RBF SVC {svc['fit'] + svc['predict']:.2f} s")
    colds.sort()
    warms.sort()
    print(f"median first fit + predict: {colds[len(colds) // 2]:.2f} s cold, "
          f"{warms[len(warms) // 2]:.2f} s warm (target cold <= 3 s)")


if __name__ == "__main__":
    main()
