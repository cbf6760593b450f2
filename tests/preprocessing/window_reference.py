"""The window features computed by plain pandas, one sequence at a time (the tests' reference)."""

import numpy as np
import pandas as pd


def pandas_window_features(X, sequence_ids, windows, statistics, min_periods=1, ddof=1,
                           keep_original=True):
    """The columns of ``WindowFeatures(...).transform`` from pandas' rolling, diff and ewm.

    Each sequence's rows are taken out on their own (in row order), so no state can pass
    from one sequence to the next whatever the order of the ids.
    """
    X = np.asarray(X, dtype=float)
    ids = np.zeros(len(X)) if sequence_ids is None else np.asarray(sequence_ids)
    columns = []
    for j in range(X.shape[1]):
        for k in windows:
            m = k if min_periods is None else min_periods
            for stat in statistics:
                column = np.empty(len(X))
                for s in pd.unique(ids):
                    rows = np.flatnonzero(ids == s)
                    x = pd.Series(X[rows, j])
                    if stat == "diff":
                        value = x.diff(k)
                    elif stat == "ewm":
                        value = x.ewm(span=k, adjust=False, min_periods=m).mean()
                    elif stat == "std":
                        value = x.rolling(k, min_periods=m).std(ddof=ddof)
                    else:
                        value = getattr(x.rolling(k, min_periods=m), stat)()
                    column[rows] = value.to_numpy()
                columns.append(column)
    features = np.column_stack(columns) if columns else np.empty((len(X), 0))
    return np.hstack([X, features]) if keep_original else features
