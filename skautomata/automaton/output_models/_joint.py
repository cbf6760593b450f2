"""The paper's joint output symbol, backed off hierarchically to the factorised model.

    L = T[v, z, z'] Q(w | z, v, z')^g
    Q(w | z, v, z') = lam (v, z, z') P(w | z) + (1 - lam) C(v, z, z', w) / N(v, z, z')
    P(w | z)        = mu(z) prod_j P(w_j | z) + (1 - mu) C(z, w) / N(z)

The back-off weights follow Witten and Bell: ``lam = a u / (n + a u)`` with
n the steps and u the distinct symbols seen in the context, and
``a = joint_smoothing``. A context whose symbols keep repeating keeps its
counts (the paper's frequencies as a -> 0); a context where nearly every
tuple is new (many columns) falls back to the factorised model; a = inf is
the factorised model itself (the independent one). The counts are kept apart
from ``a`` (:meth:`JointOutputModel.set_smoothing`), so the held-out choice
of ``a`` refits nothing, and a model read from a file holds the same counts.
The marginal over w is T exactly, so ``transition_bias`` acts as in the
independent model.
"""

from __future__ import annotations

import numpy as np

from ..._core import Frame, KernelModel, powers
from ..._core.scoring import FactoredBlocks
from .._counts import merge_keyed, sorted_unique
from .._symbols import _DENSE_SPAN, ColumnCodes, SymbolTable, encode_joint_pairs
from ._base import TABLE_FLOOR, OnlineEncoder, OutputModel
from ._capabilities import (BackOffOutputModel, CountingOutputModel, StorableOutputModel,
                            TunableOutputModel)
from ._independent import ColumnCounter, ColumnCounts, IndependentOutputModel, weighted_counts

# The dense step matrices (pairs x states x states) stop here (512 MB).
_MAX_BLOCK_CELLS = 2**26
#: Back-off strengths a tried by ``smoothing="auto"``: 1 is Witten-Bell, inf drops the joint
#: tuple counts (the factorised model, the same as output_model="independent").
JOINT_SMOOTHING_GRID = (1.0, float("inf"))


def _witten_bell(n_steps, n_types, strength):
    """Back-off weight a u / (n + a u); 1 where the context was never seen (and for a = inf)."""
    if np.isinf(strength):
        return np.ones(np.shape(n_steps))
    prior = strength * n_types
    total = n_steps + prior
    return np.divide(prior, total, out=np.ones_like(total, dtype=float), where=total > 0)


class TupleCounts:
    """The joint model's unweighted counts; counts of disjoint parts add up (``a + b``).

    Attributes
    ----------
    columns : ColumnCounts
        The per-column counts of the factorised back-off.
    tuples : ndarray of shape (n_tuples, n_outputs)
        The output tuples met.
    state : ndarray of shape (n_tuples, n_states)
        C(w, z): steps of each state with each tuple.
    entry_ctx, entry_tuple, entry_count : ndarray of shape (n_entries,)
        C(v, z, z', w) of the feasible transitions met: the context
        ``(v * N + z) * N + z'``, the row of the tuple w in ``tuples``, and the count.
    n_contexts : int
        n_inputs * N * N.
    """

    def __init__(self, columns, tuples, state, entry_ctx, entry_tuple, entry_count, n_contexts):
        self.columns, self.tuples, self.state = columns, tuples, state
        self.entry_ctx, self.entry_tuple, self.entry_count = entry_ctx, entry_tuple, entry_count
        self.n_contexts = n_contexts

    def __add__(self, other: "TupleCounts") -> "TupleCounts":
        tuples, state, where_a, where_b = merge_keyed(self.tuples, self.state, other.tuples,
                                                      other.state)
        n = np.int64(len(tuples))
        keys_a = self.entry_ctx * n + where_a[self.entry_tuple]
        keys_b = other.entry_ctx * n + where_b[other.entry_tuple]
        keys, counts, _, _ = merge_keyed(keys_a, self.entry_count, keys_b, other.entry_count)
        return TupleCounts(self.columns + other.columns, tuples, state, keys // n, keys % n,
                           counts, self.n_contexts)

    def __neg__(self) -> "TupleCounts":
        return self.scaled(-1.0)

    def scaled(self, factor: float) -> "TupleCounts":
        """Every count times ``factor``."""
        return TupleCounts(self.columns.scaled(factor), self.tuples, factor * self.state,
                           self.entry_ctx, self.entry_tuple, factor * self.entry_count,
                           self.n_contexts)


def _tuple_symbols(outputs, values):
    """Symbol of each row among the distinct tuples of ``outputs`` (columns' ``values``), the
    number of symbols, and a row of each symbol."""
    column_codes = ColumnCodes.from_values(values)
    codes = column_codes.encode(outputs)
    symbols, sym = SymbolTable.of_rows(codes, column_codes.sizes + 1)
    first = np.zeros(symbols.n_symbols, dtype=np.int64)
    first[sym] = np.arange(len(sym))  # a row of each symbol (its rows are equal)
    return sym, symbols.n_symbols, first


def _types(counts):
    """Distinct types seen, from (possibly expected) counts: sum of min(1, count).

    A type counted once or more adds 1, as in Witten and Bell; an expected count
    below one (a posterior of an E-step) adds that much.
    """
    return np.minimum(np.maximum(counts, 0.0), 1.0)


class _TupleCounter(ColumnCounter):
    """Expected joint counts of fixed rows. The pair posteriors are summed per (input, tuple)
    of step k: C(v, z, z', w_k) needs nothing finer."""

    def __init__(self, outputs, V, mask):
        super().__init__(outputs, V, mask)
        self.mask = mask
        self.sym, R, first = _tuple_symbols(outputs, self.values)
        self.R, self.tuples = R, outputs[first]
        keys, group = np.unique(np.asarray(V, dtype=np.int64) * np.int64(R) + self.sym,
                                return_inverse=True)
        self.keys, self.group, self.group_input = keys, group.ravel().astype(np.int64), keys // R

    def count(self, gamma, pairs):
        N, R, keys = gamma.shape[1], self.R, self.keys
        C = weighted_counts(self.sym, R, gamma)
        g, z, zn = np.nonzero(pairs * self.mask[self.group_input])
        ctx = (self.group_input[g] * N + z) * N + zn
        return TupleCounts(super().count(gamma), self.tuples, C, ctx, keys[g] % R,
                           pairs[g, z, zn], self.mask.shape[0] * N * N)


class JointOutputModel(CountingOutputModel, TunableOutputModel, StorableOutputModel,
                       BackOffOutputModel, OutputModel):
    """The joint symbol w (the tuple of all output columns) with a Witten-Bell back-off.

    ``output_model="joint"`` of :class:`StochasticAutomatonClassifier` (the
    paper's automaton); see the module docstring for the equations.

    Parameters
    ----------
    pseudocount : float >= 0, default=1.0
        Pseudo-count of the factorised back-off's per-column tables (as in
        :class:`IndependentOutputModel`).
    smoothing : float >= 0, inf or "auto", default="auto"
        Strength a of the back-off. A context (a transition, or a state)
        seen n times with u distinct tuples gives its counts the weight
        n / (n + a u) and the back-off the rest (1: Witten-Bell). ``0`` is
        the paper's pure frequency count (a tuple never seen is then
        impossible); ``inf`` drops the joint counts (the factorised model,
        the same as :class:`IndependentOutputModel`). ``"auto"``: with the
        classifier's ``output_weight="auto"``, chosen with the output weight
        on held-out sequences between 1 and inf, where 1 gives way only to a
        clearly better inf (one standard error of the per-fold differences):
        the tuple counts can be sharp about an interaction between columns
        that holds in the training period only, and sequences they never saw
        tell whether they carry over. With a fixed output weight, 1. The
        choice is the classifier's ``joint_smoothing_``.

    Attributes
    ----------
    factorised : IndependentOutputModel
        The back-off prod_j P(w_j | z).
    symbol_rows : ndarray of shape (n_symbols, n_outputs)
        The output tuples seen in training.
    state_probabilities : ndarray of shape (n_symbols, n_states)
        The backed-off P(w | z) of each seen tuple, at output weight 1.
    smoothing_ : float
        The back-off strength in use.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import JointOutputModel
    >>> X = np.array([[0, 1], [0, 1], [1, 0], [1, 0], [0, 1], [1, 0]])
    >>> clf = StochasticAutomatonClassifier(output_model=JointOutputModel(), output_weight=1.0)
    >>> clf.fit(X, [0, 0, 1, 1, 0, 1]).output_symbols_.tolist()
    [[0, 1], [1, 0]]
    """

    name = "joint"
    tuned_parameter = "smoothing"
    tuning_name = "joint_smoothing"
    tuning_reference = 1.0
    candidates = JOINT_SMOOTHING_GRID

    def __init__(self, pseudocount: float = 1.0, smoothing="auto"):
        self.pseudocount = pseudocount
        self.smoothing = smoothing

    # ---------------------------------------------------------- identification
    def count(self, outputs, steps):
        return self.count_parts(outputs, steps, np.zeros(len(steps.Z), dtype=np.int64), 1)[0]

    def count_parts(self, outputs, steps, part, n_parts):
        # one pass for every part; the parts share the table of tuples met in any of them
        N, P = steps.n_states, n_parts
        part = np.asarray(part, dtype=np.int64)
        columns = ColumnCounts.of_parts(outputs, steps.Z, N, part, P)
        sym, R, first = _tuple_symbols(outputs, columns[0].values)
        # state level counts C(z, w)
        Z = steps.Z
        C = np.bincount((part * R + sym) * N + Z, minlength=P * R * N).reshape(P, R, N)
        C = C.astype(float)
        # transition level: counts C(v, z, z', w) inside sequences, feasible ones only
        k = steps.inside()
        v, z, zn, s = steps.V[k], Z[k], Z[k + 1], sym[k]
        keep = steps.mask[v, z, zn]
        n_contexts = steps.n_inputs * N * N
        ctx = (part[k][keep] * n_contexts + (v[keep] * N + z[keep]) * N + zn[keep])
        keys = ctx * np.int64(R) + s[keep]
        span = P * n_contexts * R
        if span <= 4 * len(keys) + _DENSE_SPAN:  # no sort: count every possible key
            entries = np.bincount(keys, minlength=span)
            key = np.flatnonzero(entries)
            entries = entries[key].astype(float)
        else:
            key, inverse = np.unique(keys, return_inverse=True)
            entries = np.bincount(inverse.ravel(), minlength=len(key)).astype(float)
        ctx, tuple_of = key // R, key % R
        bounds = np.searchsorted(ctx // n_contexts, np.arange(P + 1))
        tuples = outputs[first]
        return [TupleCounts(columns[p], tuples, C[p], ctx[lo:hi] % n_contexts,
                            tuple_of[lo:hi], entries[lo:hi], n_contexts)
                for p, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:]))]

    def expected_counter(self, outputs, V, mask):
        return _TupleCounter(outputs, V, mask)

    def fit_counts(self, counts, weight):
        N = len(counts.columns.state)
        factorised = IndependentOutputModel(self.pseudocount).fit_counts(
            counts.columns, weight)
        seen = counts.state.sum(axis=1) > 0
        rows = counts.tuples[seen]
        codes = factorised.codes.encode(rows)
        symbols = SymbolTable(codes, factorised.codes.sizes + 1)
        R = symbols.n_symbols
        symbol_of = np.full(len(seen), -1, dtype=np.int64)
        symbol_of[seen] = symbols.encode(codes)
        symbol_rows = np.empty_like(rows)
        symbol_rows[symbol_of[seen]] = rows
        C = np.zeros((R, N))
        C[symbol_of[seen]] = counts.state[seen] * weight
        n_state = C.sum(axis=0)
        state_freq = np.divide(C, n_state, out=np.zeros_like(C), where=n_state > 0)

        present = counts.entry_count > 0
        ctx = counts.entry_ctx[present]
        key = ctx * np.int64(R) + symbol_of[counts.entry_tuple[present]]
        order = np.argsort(key, kind="stable")
        key, entries = key[order], counts.entry_count[present][order]
        ctx = key // R
        n_contexts = int(counts.n_contexts)
        w = entries * weight[(ctx // N) % N]
        n_ctx_w = np.bincount(ctx, weights=w, minlength=n_contexts)
        ctx_steps = np.bincount(ctx, weights=entries, minlength=n_contexts)
        self._set_counts(factorised, symbols, symbol_rows, state_freq,
                         counts.columns.state.astype(float), ctx, key % R,
                         w / n_ctx_w[ctx], ctx_steps, (n_contexts // (N * N), N, N),
                         state_types=_types(counts.state[seen]).sum(axis=0),
                         ctx_types=np.bincount(ctx, weights=_types(entries),
                                               minlength=n_contexts))
        return self

    def _set_counts(self, factorised, symbols, symbol_rows, state_freq, state_steps, ctx, sym,
                    freq, ctx_steps, ctx_shape, state_types=None, ctx_types=None):
        """Everything the model derives from its counts (the one path of fit and file).

        ``state_types``, ``ctx_types``: the distinct tuples seen per state and per
        transition context (default: the entries present, as for whole counts).
        """
        N = ctx_shape[1]
        R = symbols.n_symbols
        self.factorised, self.symbols, self.n_symbols = factorised, symbols, R
        self.symbol_rows = symbol_rows
        self._state_freq, self._state_steps = state_freq, np.asarray(state_steps, float)
        self._state_types = (state_freq > 0).sum(axis=0) if state_types is None \
            else np.asarray(state_types, float)
        with np.errstate(divide="ignore"):
            self._log_factorised = factorised.log_probability(factorised.codes.encode(symbol_rows))
        self._ctx, self._sym, self._freq = ctx, sym, freq
        self._ctx_steps = np.asarray(ctx_steps, float)
        self._ctx_types = np.bincount(ctx, minlength=int(np.prod(ctx_shape))) \
            if ctx_types is None else np.asarray(ctx_types, float)
        self._ctx_shape = ctx_shape
        # pair index of each entry: the observed (input, symbol) pairs, sorted
        pair_key = (ctx // (N * N)) * np.int64(R) + sym
        self._order = np.argsort(pair_key, kind="stable")
        self.pairs, pair_of_entry = sorted_unique(pair_key[self._order])
        self.ptr = np.searchsorted(pair_of_entry, np.arange(len(self.pairs) + 2)).astype(np.int64)
        self.__dict__.pop("_pair_lookup", None)
        self.__dict__.pop("_entry_arrays", None)
        self.__dict__.pop("_smoothing_made", None)
        self.set_smoothing(self.tuned_value())

    def set_smoothing(self, smoothing: float) -> None:
        """Back-off weights for strength ``smoothing`` from the stored counts.

        P(w | z) = mu(z) P_ind(w | z) + (1 - mu) C(z, w) / N(z) and the
        per-transition weights lam; ``inf`` gives mu = lam = 1, the factorised
        model alone.
        """
        a = float(smoothing)
        if not a >= 0:
            raise ValueError(f"smoothing must be a number >= 0, inf or 'auto', got {smoothing!r}")
        if self.__dict__.get("_smoothing_made") == a:  # made from these counts already
            return
        self.smoothing_ = a
        mu = _witten_bell(self._state_steps, self._state_types, a)
        with np.errstate(divide="ignore"):
            log_backoff = np.log(mu) + self._log_factorised
        freq = self._state_freq
        p_z = np.exp(log_backoff) + (1 - mu) * freq
        positive = np.isfinite(log_backoff) | (freq > 0)
        self.state_probabilities = np.where(positive, np.maximum(p_z, TABLE_FLOOR), 0.0)
        self.mu = mu
        self.lam = _witten_bell(self._ctx_steps, self._ctx_types, a).reshape(self._ctx_shape)
        self._smoothing_made = a
        self.__dict__.pop("_weighted_table", None)

    def symbol_table(self, weight: float = 1.0) -> np.ndarray:
        """P(w | z)^g of each seen tuple at output weight ``weight`` (the last one's kept)."""
        weight = float(weight)
        kept = self.__dict__.get("_weighted_table")
        if kept is None or kept[0] != weight:
            kept = self._weighted_table = (weight, self.state_probabilities ** weight)
        return kept[1]

    # ---------------------------------------------------------------- tuning
    def set_tuning(self, value):
        # inf too stays a joint model (equal to the factorised one): the same compiled
        # kernel as the other strengths, not a second one to compile
        self.set_smoothing(value)

    # ------------------------------------------------------------- inference
    def kernel_model(self, T, P0, weight=1.0):
        N = T.shape[1]
        n_pairs = len(self.pairs)
        if n_pairs * N * N > _MAX_BLOCK_CELLS:
            raise ValueError(
                f"the joint model has {n_pairs} observed (input, symbol) pairs for {N} states: "
                f"{n_pairs * N * N:,} step-matrix cells exceed the limit of "
                f"{_MAX_BLOCK_CELLS:,}. Use output_model='independent', fewer output columns "
                "or levels, or an estimator output model")
        cell, row, pair_v, by_input, lam_g, E, wide, difference, T_entry = self._entries(T,
                                                                                        weight)
        Td = np.ascontiguousarray(T * lam_g)
        # one dense step matrix per observed pair, E[z] Td[v, z, z'] + C[z, z'], then the
        # blocks Td[v] used (with their own E) by every other step
        n_blocks = n_pairs + len(Td)
        blocks = np.empty((n_blocks, N, N))
        block_lik = np.empty((n_blocks, N))
        Td_lik = Td.sum(axis=2)
        if by_input is None or n_pairs * N * N < 2**12:
            np.multiply(E[:, :, None], Td[pair_v], out=blocks[:n_pairs])
            np.multiply(E, Td_lik[pair_v], out=block_lik[:n_pairs])
        else:  # the pairs of each input are contiguous: no gathered copy of Td
            # few states: E repeated along z', so that numpy's inner loop runs over N * N cells
            wide = E[:, :, None] if wide is None else wide
            flat = blocks if N >= 8 else blocks.reshape(n_blocks, -1)
            for v, lo, hi in by_input:
                np.multiply(wide[lo:hi], Td[v].reshape(-1) if N < 8 else Td[v], out=flat[lo:hi])
                np.multiply(E[lo:hi], Td_lik[v], out=block_lik[lo:hi])
        blocks[n_pairs:] = Td
        block_lik[n_pairs:] = Td_lik
        # each (pair, z, z') holds at most one entry: a plain indexed add, no np.add.at;
        # the row sums are E[z] sum_z' Td[v, z, z'] plus their row's corrections
        if self.smoothing_ != np.inf:  # a = inf: Q is the back-off, no corrections
            correction = T_entry * difference
            blocks.reshape(-1)[cell] += correction
            block_lik[:n_pairs] += np.bincount(row, weights=correction,
                                               minlength=n_pairs * N).reshape(n_pairs, N)
        return KernelModel(T, Td, P0, True, blocks, block_lik)

    def _entries(self, T, weight):
        """What the step blocks take from the stored entries, in pair order: the flat index
        of each entry's block cell and its row, the input of each pair and the inputs'
        ranges of pairs; lam^g, E = P(w | z)^g of each pair (with fewer than 8 states also
        repeated along z') and Q^g - (lam P(w | z))^g of each entry; and T[v, z, z'] at each
        entry.

        The index arrays depend on the counts only (made once), lam^g, E and Q^g - ... on the
        output weight and the strength in use (kept for the last ones: the temporal
        strengths share them), T[v, z, z'] on the transitions (the last few kept)."""
        cache = self._entry_cache()
        N = self._ctx_shape[1]
        pair_s = cache["entry"][5]
        strength = self._strength_entries(cache)
        g = float(weight)
        table = self.symbol_table(g)
        weighted = cache["weight"]
        if weighted is None or weighted[0] is not table or weighted[1] is not strength \
                or weighted[2] != g:
            backoff, q = strength[2], strength[3]
            E = table[pair_s]
            weighted = cache["weight"] = (table, strength, g, self.lam ** g, E,
                                          np.repeat(E, N, axis=1) if N < 8 else None,
                                          q ** g - backoff ** g)
        return (*cache["index"], *weighted[3:], self._transition_entries(cache, T))

    def _entry_cache(self):
        """The stored entries' index arrays (made once per counts), with room for the
        strength's, the weight's and the transitions' entries."""
        cache = self.__dict__.get("_entry_arrays")
        N, R, n_pairs = self._ctx_shape[1], self.n_symbols, len(self.pairs)
        if cache is None:
            ctx = self._ctx[self._order]
            v, z, zn = ctx // (N * N), (ctx // N) % N, ctx % N
            pair_of_entry = np.repeat(np.arange(n_pairs), np.diff(self.ptr[:n_pairs + 1]))
            pair_v = self.pairs // R
            inputs = np.unique(pair_v)
            bounds = np.searchsorted(pair_v, np.append(inputs, inputs[-1] + 1)) \
                if len(inputs) else np.zeros(1, np.int64)
            by_input = None if len(inputs) > 16 else [
                (int(u), int(bounds[i]), int(bounds[i + 1])) for i, u in enumerate(inputs)]
            row = pair_of_entry * N + z
            cache = self._entry_arrays = {
                "index": (row * N + zn, row, pair_v, by_input),
                "entry": (v, z, zn, self._sym[self._order], self._freq[self._order],
                          self.pairs % R),
                "strength": None, "weight": None, "transitions": {}}
        return cache

    def _strength_entries(self, cache):
        """lam P(w | z) and Q of each entry for the strength in use (kept for the last one)."""
        v, z, zn, s, freq, _ = cache["entry"]
        strength = cache["strength"]
        if strength is None or strength[0] is not self.lam \
                or strength[1] is not self.state_probabilities:
            lam = self.lam[v, z, zn]
            backoff = lam * self.state_probabilities[s, z]
            strength = cache["strength"] = (self.lam, self.state_probabilities, backoff,
                                            backoff + (1 - lam) * freq)
        return strength

    @staticmethod
    def _transition_entries(cache, T):
        """T[v, z, z'] at each entry; each T is kept with its values (the last few), so that
        its id is not reused meanwhile."""
        v, z, zn = cache["entry"][:3]
        transitions = cache["transitions"]
        kept = transitions.get(id(T))
        if kept is None or kept[0] is not T:
            if len(transitions) >= 4:
                transitions.clear()
            kept = transitions[id(T)] = (T, T[v, z, zn])
        return kept[1]

    def scoring_kernels(self, transitions, P0, weights, W):
        Td, *blocks, W = self._weighted_kernels(transitions, weights, W)
        return np.stack(transitions), W, Td, FactoredBlocks(*blocks)

    def _weighted_kernels(self, transitions, weights, W):
        """The kernels of every (transitions, weight) at once, their step blocks factored,
        for held-out scoring (:func:`~skautomata._core.scoring.held_out_losses`).

        Block p of a candidate is what :meth:`kernel_model` makes at that weight,
        ``E[p, z] Td[v, z, z'] + C[p, z, z']``, given as its factors:
        only the pairs that the steps of ``W`` (a frame's indices) use, renumbered.
        Returns ``(Td, pair_v, E, ptr, entry_z, entry_zn, T_entry, difference, W)``:
        Td stacked along a first axis of ``len(transitions) * len(weights)`` candidates
        (transitions major); the pairs' inputs, E of each weight, the pairs' ranges
        ``ptr`` of entries and the entries' cells; C's entries as their factors, T at
        each entry for each transitions and ``Q^g - (lam P(w | z))^g`` for each weight
        (none for the factorised strength, a = inf); and W with its block column
        renumbered.
        """
        T0 = transitions[0]
        N, M = T0.shape[1], len(T0)
        n_pairs = len(self.pairs)
        cache = self._entry_cache()
        _, _, pair_v, _ = cache["index"]
        _, z, zn, _, _, pair_s = cache["entry"]
        block = W[:, -1]
        seen = np.zeros(n_pairs + M, dtype=bool)
        seen[block] = True
        used = np.flatnonzero(seen[:n_pairs])
        renumber = np.empty(len(seen), dtype=np.int64)
        renumber[used] = np.arange(len(used))
        renumber[n_pairs:] = len(used) + np.arange(M)
        W = W.copy()
        W[:, -1] = renumber[block]
        # the entries of the used pairs (none for a = inf: Q is the back-off)
        counts = self.ptr[used + 1] - self.ptr[used]
        if self.smoothing_ == np.inf:
            counts = np.zeros_like(counts)
        ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        entry = np.repeat(self.ptr[used] - ptr[:-1], counts) + np.arange(ptr[-1])
        G, S = len(weights), len(transitions)
        # every power at once: lam^g bit for bit the scalar powers kernel_model takes one by
        # one (Td is the kernel model's), the many others within rounding
        lam_g = powers(self.lam, weights)
        E = powers(self.state_probabilities[pair_s[used]], weights, exact=False)
        Td = (np.stack(transitions)[:, None] * lam_g[None]).reshape(S * G, M, N, N)
        if len(entry):
            _, backoff, q = self._strength_entries(cache)[1:]
            difference = powers(q[entry], weights, exact=False) \
                - powers(backoff[entry], weights, exact=False)
            T_entry = np.stack([self._transition_entries(cache, T)[entry] for T in transitions])
        else:
            difference, T_entry = np.zeros((G, 0)), np.zeros((S, 0))
        return (Td, pair_v[used], E, ptr, z[entry], zn[entry], T_entry, difference, W)

    def _direct_pair_table(self):
        """Direct table of the observed (input, symbol) pairs (``len(pairs)`` where absent),
        or None when the key span is too large for one."""
        n_pairs = len(self.pairs)
        span = int(self.pairs[-1]) + 1 if n_pairs else 0
        if span > _DENSE_SPAN:
            return None
        table = self.__dict__.get("_pair_lookup")
        if table is None:
            table = np.full(span + 1, n_pairs, dtype=np.int64)
            table[self.pairs] = np.arange(n_pairs)
            self._pair_lookup = table
        return table

    def _pair_index(self, pair_key):
        """Index of each (input, symbol) key among the observed pairs; len(pairs) if absent."""
        n_pairs = len(self.pairs)
        table = self._direct_pair_table()
        if table is not None:
            return table[np.minimum(pair_key, len(table) - 1)]
        pair = np.searchsorted(self.pairs, pair_key)
        found = pair < n_pairs
        found[found] = self.pairs[pair[found]] == pair_key[found]
        return np.where(found, pair, n_pairs)

    def _indices(self, outputs, V):
        """(row, block) per step, with -1 as the row of a tuple never seen; and the codes
        of those unseen rows."""
        codes = self.factorised.codes
        flat = codes.flat_tables()
        pair_table = self._direct_pair_table()
        if flat is not None and self.symbols.dense is not None and pair_table is not None \
                and outputs.shape[1]:
            # the common case (few levels): one compiled pass, no temporaries
            W = np.empty((len(outputs), 2), dtype=np.int64)
            n_unseen = encode_joint_pairs(np.ascontiguousarray(outputs), *flat,
                                          self.symbols.dense, self.n_symbols, V, pair_table,
                                          len(self.pairs), W)
            unseen = np.flatnonzero(W[:, 0] < 0) if n_unseen else np.zeros(0, np.int64)
            return W, unseen, codes.encode(outputs[unseen])
        all_codes = codes.encode(outputs)
        sym = self.symbols.encode(all_codes)
        R, n_pairs = self.n_symbols, len(self.pairs)
        seen = sym < R
        pair = self._pair_index(V * np.int64(R) + np.where(seen, sym, 0))
        found = (pair < n_pairs) & seen
        W = np.column_stack([np.where(found, R, np.where(seen, sym, -1)),
                             np.where(found, pair, n_pairs + V)]).astype(np.int64)
        unseen = np.flatnonzero(~seen)
        return W, unseen, all_codes[unseen]

    def backed_off(self, outputs, V):
        """Bool per row: its tuple was never seen in training (the back-off's probability)."""
        _, unseen, _ = self._indices(outputs, np.asarray(V, dtype=np.int64))
        flags = np.zeros(len(outputs), dtype=bool)
        flags[unseen] = True
        return flags

    def backoff_log_probability(self, codes: np.ndarray, weight: float = 1.0) -> np.ndarray:
        """log (mu prod_j P(w_j | z))^g for rows of codes of tuples never seen, shape (n, N)."""
        with np.errstate(divide="ignore"):
            return weight * (self.factorised.log_probability(codes) + np.log(self.mu))

    def frame(self, outputs, V, weight=1.0):
        """Rows of O: the seen symbols' P(w | z)^g, a row of ones, then one back-off row per
        step whose tuple was never seen; W = (row of O, block)."""
        return self._frame(*self._indices(outputs, V), weight)

    def tuned_frames(self, outputs, V, candidates):
        # the strengths share the rows' indices; only the probabilities differ
        indices = self._indices(outputs, V)
        for candidate in candidates:
            self.set_tuning(candidate)
            W, unseen, unseen_codes = indices
            yield candidate, self._frame(W.copy(), unseen, unseen_codes)

    def _frame(self, W, unseen, unseen_codes, weight=1.0):
        """The frame of the rows' indices (:meth:`_indices`); W's unseen rows are set here."""
        R, n = self.n_symbols, len(W)
        log_scale = None
        table = self.symbol_table(weight)
        O = np.vstack([table, np.ones((1, table.shape[1]))])
        if unseen.size:
            logp = self.backoff_log_probability(unseen_codes, weight)
            peak = logp.max(axis=1, keepdims=True)
            peak[~np.isfinite(peak)] = 0.0
            O = np.vstack([O, np.exp(logp - peak)])
            W[unseen, 0] = R + 1 + np.arange(unseen.size)
            log_scale = np.zeros(n)
            log_scale[unseen] = peak[:, 0]
        return Frame(W=W, O=O[None], log_scale=log_scale, unseen=unseen.size / max(n, 1))

    def online_encoder(self, weight=1.0):
        return _JointEncoder(self, weight)

    def fitted_attributes(self):
        return {**self.factorised.fitted_attributes(),
                "output_symbols_": self.symbol_rows,
                "symbol_probabilities_": self.state_probabilities,
                "joint_smoothing_": self.smoothing_}

    # ------------------------------------------------------------ model file
    def to_arrays(self):
        meta, arrays = self.factorised.to_arrays()
        arrays = {f"factorised.{k}": a for k, a in arrays.items()}
        arrays.update(symbol_rows=self.symbol_rows.astype(np.int64), state_freq=self._state_freq,
                      state_steps=self._state_steps, ctx=self._ctx.astype(np.int64),
                      sym=self._sym.astype(np.int64), freq=self._freq,
                      ctx_steps=self._ctx_steps, state_types=self._state_types,
                      ctx_types=self._ctx_types.astype(float))
        # the strength in use, never "auto"; "inf" as a string (JSON has no infinity)
        a = self.smoothing_
        return {"factorised": meta, "smoothing": "inf" if np.isinf(a) else a}, arrays

    @classmethod
    def from_arrays(cls, meta, arrays, *, n_states, n_inputs, n_outputs):
        N, M = n_states, n_inputs
        factorised_meta = meta.get("factorised")
        if not isinstance(factorised_meta, dict):
            arrays.fail("the joint output model has no 'factorised' section")
        sub = type(arrays)(arrays._arrays, arrays.source, arrays.prefix + "factorised.")
        factorised = IndependentOutputModel.from_arrays(factorised_meta, sub, n_states=N,
                                                        n_inputs=M, n_outputs=n_outputs)
        a = meta.get("smoothing")
        a = np.inf if a == "inf" else a
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not a >= 0:
            arrays.fail("the joint output model's 'smoothing' must be a number >= 0 or \"inf\"")
        codes = factorised.codes
        rows = arrays.array("symbol_rows", kind="i", ndim=2)
        if rows.shape[1] != len(codes.values) or rows.shape[0] == 0:
            arrays.fail("array 'symbol_rows' must hold one row of output values per symbol")
        R = rows.shape[0]
        symbols = SymbolTable(codes.encode(rows), codes.sizes + 1)
        if not np.array_equal(symbols.encode(codes.encode(rows)), np.arange(R)):
            arrays.fail("array 'symbol_rows' is not the sorted list of distinct training tuples")
        state_freq = arrays.array("state_freq", (R, N))
        seen_states = state_freq.sum(axis=0) > 0
        arrays.check_probabilities("state_freq", state_freq[:, seen_states], axis=0)
        # (expected) step counts: numbers >= 0; whole numbers in a file of labelled counts
        state_steps = arrays.array("state_steps", (N,))
        ctx = arrays.array("ctx", kind="i", ndim=1)
        n = ctx.shape[0]
        sym = arrays.array("sym", (n,), kind="i")
        freq = arrays.array("freq", (n,))
        ctx_steps = arrays.array("ctx_steps", (M * N * N,))
        arrays.in_range("ctx", ctx, 0, M * N * N)
        arrays.in_range("sym", sym, 0, R)
        arrays.in_range("state_steps", state_steps, 0, np.inf)
        arrays.in_range("ctx_steps", ctx_steps, 0, np.inf)
        state_types = ctx_types = None
        if "state_types" in arrays or "ctx_types" in arrays:
            state_types = arrays.array("state_types", (N,))
            ctx_types = arrays.array("ctx_types", (M * N * N,))
            arrays.in_range("state_types", state_types, 0, R + 1)
            arrays.in_range("ctx_types", ctx_types, 0, R + 1)
        if np.any((freq <= 0) | (freq > 1)):
            arrays.fail("array 'freq' must hold frequencies in (0, 1]")
        keys = ctx * np.int64(R) + sym
        if np.any(np.diff(keys) <= 0):
            arrays.fail("arrays 'ctx' and 'sym' must list distinct (context, symbol) entries "
                        "in sorted order")
        per_context = np.bincount(ctx, weights=freq, minlength=M * N * N)[np.unique(ctx)]
        if np.any(np.abs(per_context - 1) > 1e-6):
            arrays.fail("array 'freq' does not sum to one within each transition context")
        if np.any(ctx_steps[ctx] == 0) or np.any((state_steps == 0) & seen_states):
            arrays.fail("the joint counts are inconsistent: frequencies in a context never seen")
        model = cls(factorised.pseudocount, float(a))
        model._set_counts(factorised, symbols, rows, state_freq, state_steps, ctx, sym, freq,
                          ctx_steps, (M, N, N), state_types, ctx_types)
        return model


class _JointEncoder(OnlineEncoder):
    """Dictionaries replace the vectorised encoders: a row costs a few lookups, and an
    unseen tuple one small numpy product."""

    def __init__(self, output_model, weight=1.0):
        super().__init__(output_model, weight)
        m = output_model
        R = m.n_symbols
        self.R = R
        rows = m.factorised.codes.encode(m.symbol_rows)
        self.symbol_of = {tuple(int(c) for c in row): s for s, row in enumerate(rows)}
        self.pair_of = {(int(k) // R, int(k) % R): p for p, k in enumerate(m.pairs)}
        self.no_pair = len(m.pairs)
        self.W = np.zeros((1, 2), dtype=np.int64)
        table = m.symbol_table(weight)
        n_states = table.shape[1]
        self.O = np.vstack([table, np.ones((1, n_states)), np.zeros((1, n_states))])[None]

    def encode(self, outputs, v):
        m = self.output_model
        codes = m.factorised.codes.encode_row(outputs)
        symbol = self.symbol_of.get(tuple(codes))
        if symbol is not None:
            pair = self.pair_of.get((v, symbol))
            if pair is None:  # a seen tuple under an input it never met: E = P(w|z)^g, Td[v]
                self.W[0, 0], self.W[0, 1] = symbol, self.no_pair + v
            else:             # the pair's block holds the whole step matrix
                self.W[0, 0], self.W[0, 1] = self.R, pair
            return self.W, self.O, 0.0
        # a tuple never seen: the factorised back-off, (mu prod_j P(w_j | z))^g
        logp = m.backoff_log_probability(np.asarray([codes], dtype=np.int64), self.weight)[0]
        peak = logp.max()
        peak = peak if np.isfinite(peak) else 0.0
        self.O[0, self.R + 1] = np.exp(logp - peak)
        self.W[0, 0] = self.R + 1
        self.W[0, 1] = self.no_pair + v
        return self.W, self.O, float(peak)
