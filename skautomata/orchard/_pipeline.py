"""The orchard's automaton: quantised signals, the motion input and the map's topology."""

from __future__ import annotations

import numpy as np
from sklearn.compose import ColumnTransformer
from sklearn.pipeline import make_pipeline

from skautomata.automaton import StochasticAutomatonClassifier
from skautomata.datasets import ORCHARD_SIGNALS, ZONE_ADJACENCY, ZONE_NAMES
from skautomata.quantisation import OptimisedQuantiser


def _zone_codes(classes):
    """Zone code (1..4) of each label, or None when the labels are not the four zones.

    Labels are recognised as the codes 1..4, as 0..3, or by zone name (its
    first word is enough, any case).
    """
    labels = list(classes)
    if len(labels) != len(ZONE_NAMES):
        return None
    try:
        codes = [int(c) for c in labels]
    except (TypeError, ValueError):
        by_name = {}
        for code, name in ZONE_NAMES.items():
            by_name[name] = by_name[name.split()[0]] = code
        codes = [by_name.get(str(c).strip().lower()) for c in labels]
        return codes if None not in codes and len(set(codes)) == len(labels) else None
    if sorted(codes) == sorted(ZONE_NAMES):
        return codes
    if sorted(codes) == [code - 1 for code in sorted(ZONE_NAMES)]:
        return [c + 1 for c in codes]
    return None


def orchard_transition_mask(classes=tuple(ZONE_NAMES), n_inputs=2, *, still_level=0,
                            adjacency=ZONE_ADJACENCY):
    """Feasible zone changes of the orchard automaton, per motion input.

    Parameters
    ----------
    classes : array-like of shape (n_states,), default=(1, 2, 3, 4)
        State labels in the automaton's order (its ``classes_``, sorted).
        Zones are recognised as the codes 1..4, as 0..3 or by name (see
        :data:`skautomata.datasets.ZONE_NAMES`); other labels get every
        change allowed while moving.
    n_inputs : int, default=2
        Number of levels of the input column.
    still_level : int, default=0
        Input level meaning "standing still": no change of zone under it.
        Ignored when there is a single input level.
    adjacency : iterable of (int, int) or None, default=ZONE_ADJACENCY
        Unordered pairs of zone codes that share a border, between which the
        vehicle may move (:data:`skautomata.datasets.ZONE_ADJACENCY`, the
        default map's); ``None``: every change allowed while moving.

    Returns
    -------
    mask : ndarray of bool of shape (n_inputs, n_states, n_states)
        ``mask[v, i, j]``: the change from state ``i`` to state ``j`` is
        feasible under input ``v``; staying is always feasible.

    See Also
    --------
    make_orchard_pipeline : the pipeline that uses this mask.

    Examples
    --------
    >>> from skautomata.orchard import orchard_transition_mask
    >>> mask = orchard_transition_mask()
    >>> mask[0].astype(int).tolist()         # standing still
    [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    >>> mask[1].astype(int).tolist()         # moving: only through the headland (2)
    [[1, 1, 0, 0], [1, 1, 1, 1], [0, 1, 1, 0], [0, 1, 0, 1]]
    >>> orchard_transition_mask(["dense", "headland", "open", "sparse"])[1].astype(int).tolist()
    [[1, 1, 0, 0], [1, 1, 1, 1], [0, 1, 1, 0], [0, 1, 0, 1]]
    """
    n_states = len(classes)
    n_inputs = int(n_inputs)
    if n_inputs < 1:
        raise ValueError(f"n_inputs must be at least 1, got {n_inputs}")
    codes = _zone_codes(classes)
    moving = np.ones((n_states, n_states), dtype=bool)
    if codes is not None and adjacency is not None:
        moving = np.eye(n_states, dtype=bool)
        position = {code: i for i, code in enumerate(codes)}
        for a, b in adjacency:
            if a in position and b in position:
                moving[position[a], position[b]] = moving[position[b], position[a]] = True
    mask = np.repeat(moving[None], n_inputs, axis=0)
    if n_inputs > 1 and 0 <= still_level < n_inputs:
        mask[still_level] = np.eye(n_states, dtype=bool)
    return mask


def make_orchard_pipeline(*, signals=ORCHARD_SIGNALS, input_feature="moving",
                          adjacency=ZONE_ADJACENCY, classes=tuple(ZONE_NAMES),
                          output_weight="auto", unlabelled=None, **params):
    """The orchard's semantic-mapping model: quantiser, then automaton driven by the motion.

    The five perception signals are quantised by one
    :class:`~skautomata.OptimisedQuantiser`; the motion column is passed on
    unchanged as the automaton's input, under which standing still forbids
    a change of zone and moving allows only the changes between adjacent
    zones (:func:`orchard_transition_mask`).

    Parameters
    ----------
    signals : sequence of str, default=ORCHARD_SIGNALS
        Columns of X to quantise (the built-in table's
        ``y_gp, y_o, y_ls, y_fs, y_vp``).
    input_feature : str, default="moving"
        Column of X holding the motion input, 0 standing still and 1 moving.
        Other columns of X are dropped.
    adjacency : iterable of (int, int) or None, default=ZONE_ADJACENCY
        Zone pairs between which the vehicle may move; ``None``: every change
        allowed while moving.
    classes : sequence, default=(1, 2, 3, 4)
        The state labels y will hold: the zone codes, 0..3 or the zone
        names (the mask is laid out in their sorted order, as the
        automaton's ``classes_``).
    output_weight : float or "auto", default="auto"
        The automaton's output weight; ``1.0`` is the paper's automaton.
    unlabelled : label or None, default=None
        The value of y marking a frame nobody labelled (e.g. ``-1``), given
        to the quantiser and the automaton (partially labelled tours).
    **params
        Other parameters of :class:`~skautomata.StochasticAutomatonClassifier`
        (e.g. ``output_model``, ``transition_bias``).

    Returns
    -------
    pipeline : Pipeline
        Unfitted; steps ``columntransformer`` (DataFrame output, the
        quantiser under the name ``levels``) and
        ``stochasticautomatonclassifier``. X is a DataFrame with the signal
        and input columns.

    See Also
    --------
    skautomata.datasets.load_orchard_signals : the built-in table this fits.

    Examples
    --------
    >>> from skautomata.datasets import load_orchard_signals
    >>> from skautomata.orchard import make_orchard_pipeline
    >>> data = load_orchard_signals(as_frame=True)
    >>> X = data.data.assign(moving=data.moving)
    >>> train = data.sequence_id != 0                    # tour 0 held out
    >>> model = make_orchard_pipeline(output_weight=1.0).fit(
    ...     X[train], data.target[train],
    ...     stochasticautomatonclassifier__sequence_ids=data.sequence_id[train])
    >>> model[-1].classes_.tolist()
    [1, 2, 3, 4]
    >>> bool(model.score(X[~train], data.target[~train]) > 0.85)
    True
    """
    if "transition_mask" in params or "input_features" in params:
        raise TypeError("make_orchard_pipeline sets transition_mask and input_features itself; "
                        "use adjacency and input_feature")
    signals = list(signals)
    quantise = ColumnTransformer(
        [("levels", OptimisedQuantiser(unlabelled=unlabelled), signals),
         ("input", "passthrough", [input_feature])],
        remainder="drop", verbose_feature_names_out=False).set_output(transform="pandas")
    automaton = StochasticAutomatonClassifier(
        input_features=[input_feature], output_weight=output_weight, unlabelled=unlabelled,
        transition_mask=orchard_transition_mask(sorted(classes), adjacency=adjacency), **params)
    return make_pipeline(quantise, automaton)
