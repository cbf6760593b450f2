"""Emission models: the output side of the behavioural function L(z', w | z, v).

One inference core, many emission models (the split of hmmlearn's
``base.py`` / ``_emissions.py``). Each model is identified from labelled
steps and, for every call, turns output rows into what the compiled kernels
take: per-step table indices ``W`` and an emission table ``O`` (see
:mod:`skautomata.inference._kernels`). The transitions T are counted
elsewhere (:mod:`._identification`) and are the same for every model.

``IndependentEmission``
    L = T[v, z, z'] prod_j P(w_j | z)^g: one frequency table per output column.
``JointEmission``
    The paper's joint symbol w (the tuple of all output columns) with a
    hierarchical back-off:

        L = T[v, z, z'] Q(w | z, v, z')^g
        Q(w | z, v, z') = lam (v, z, z') P(w | z) + (1 - lam) C(v, z, z', w) / N(v, z, z')
        P(w | z)        = mu(z) prod_j P(w_j | z) + (1 - mu) C(z, w) / N(z)

    The back-off weights follow Witten and Bell: ``lam = a u / (n + a u)``
    with n the steps and u the distinct symbols seen in the context, and
    ``a = joint_smoothing``. A context whose symbols keep repeating keeps its
    counts (the paper's frequencies as a -> 0); a context where nearly every
    tuple is new (many columns) falls back to the factorised model; a = inf
    is the factorised model itself (the independent one). The counts are
    kept apart from ``a`` (:meth:`JointEmission.set_smoothing`), so the
    held-out choice of ``a`` refits nothing. The marginal over w is T
    exactly, so ``transition_bias`` acts as in the independent model.
``EstimatorEmission``
    Any scikit-learn estimator on the raw signals: a classifier gives scaled
    likelihoods P(z | x) / P(z); a density model (``score_samples``), one
    clone per state, gives p(x | z).

``g`` is the output weight, an exponent on the output likelihood (1 = the
paper): below 1 it tempers a product of many per-column likelihoods or an
over-confident classifier.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Optional

import numpy as np
from sklearn.base import clone, is_classifier

from ..inference._kernels import KernelModel
from ._identification import count_sequences
from ._symbols import _DENSE_SPAN, ColumnCodes, SymbolTable, encode_joint_pairs

# Table entries are kept at or above this floor where the model gives a
# positive probability, so a product over many columns cannot underflow to an
# "impossible" observation (the kernels rescale only between tables).
_TABLE_FLOOR = 1e-150
# A classifier's posteriors are mixed with this share of the uniform
# distribution: a classifier that says 0 never makes an observation impossible.
_POSTERIOR_FLOOR = 1e-6
# The joint model's dense step matrices (pairs x states x states) stop here (512 MB).
_MAX_BLOCK_CELLS = 2**26


@dataclass
class LabelledSteps:
    """Labelled training steps in sequence-major order, as every model sees them."""

    Z: np.ndarray          # state codes
    V: np.ndarray          # input codes
    starts: np.ndarray     # sequence boundaries
    weight: np.ndarray     # weight of each state's samples
    mask: np.ndarray       # feasible transitions (n_inputs, N, N)

    @property
    def n_states(self) -> int:
        return self.mask.shape[1]

    @property
    def n_inputs(self) -> int:
        return self.mask.shape[0]

    def inside(self) -> np.ndarray:
        """Steps k with a successor k + 1 in the same sequence."""
        inside = np.ones(len(self.Z), dtype=bool)
        inside[self.starts[1:] - 1] = False
        return np.flatnonzero(inside)


@dataclass
class Frame:
    """What the kernels need for one call: indices W, table O and per-row log scale.

    ``unseen``: the share of rows whose symbol was never seen in training
    (joint model; 0 otherwise).
    """

    W: np.ndarray
    O: np.ndarray
    log_scale: Optional[np.ndarray] = None
    unseen: float = 0.0

    def weighted(self, weight: float) -> "Frame":
        """This frame (made at output weight 1) at another output weight.

        Every model's per-step likelihood is a product of entries of O, so
        raising O to the power ``weight`` is the weighted model.
        """
        log_scale = None if self.log_scale is None else weight * self.log_scale
        return Frame(W=self.W, O=self.O ** weight, log_scale=log_scale, unseen=self.unseen)


def _floored(table: np.ndarray) -> np.ndarray:
    return np.where(table > 0, np.maximum(table, _TABLE_FLOOR), 0.0)


class EmissionModel(ABC):
    """Base class: identification from labelled steps, then frames for the kernels."""

    has_sparse = False
    weight = 1.0

    @abstractmethod
    def fit(self, outputs: np.ndarray, steps: LabelledSteps) -> "EmissionModel":
        """Identify the model from the output rows of labelled steps."""

    def set_weight(self, weight: float) -> None:
        """Raise the output likelihood to the power ``weight``."""
        self.weight = float(weight)

    def kernel_model(self, T: np.ndarray, P0: np.ndarray) -> KernelModel:
        return KernelModel.dense(T, P0)

    @abstractmethod
    def frame(self, outputs: np.ndarray, V: np.ndarray) -> Frame:
        """The kernel inputs (W, O, log scale) for output rows and input codes V."""


class IndependentEmission(EmissionModel):
    """prod_j P(w_j | z): outputs independent given the state (frequency tables)."""

    def __init__(self, output_pseudocount: float):
        self.output_pseudocount = output_pseudocount

    def fit(self, outputs, steps):
        self.codes = ColumnCodes(outputs)
        codes = self.codes.encode(outputs)
        sizes = self.codes.sizes
        n_codes = int(sizes.max()) + 1 if sizes.size else 1
        _, out, state, _ = count_sequences(steps.Z, steps.V, codes, steps.starts, steps.weight,
                                           steps.n_inputs, steps.n_states, n_codes)
        pc = self.output_pseudocount
        tables = np.zeros_like(out)
        for j, size in enumerate(sizes):
            # size seen codes plus the unseen code, each with the pseudo-count
            denom = state + pc * (size + 1)
            tables[j, :size + 1] = np.divide(out[j, :size + 1] + pc, denom,
                                             out=np.zeros((size + 1, len(state))),
                                             where=denom > 0)
        if tables.shape[0] == 0:
            tables = np.ones((0, 1, steps.n_states))
        self.probabilities = _floored(tables)
        self.tables = self.probabilities
        return self

    def set_weight(self, weight):
        super().set_weight(weight)
        self.tables = self.probabilities if weight == 1.0 else self.probabilities ** weight

    def log_probability(self, codes: np.ndarray) -> np.ndarray:
        """log prod_j P(w_j | z) for rows of codes, shape (n, N), weight 1."""
        out = np.zeros((codes.shape[0], self.probabilities.shape[2]))
        with np.errstate(divide="ignore"):
            for j in range(codes.shape[1]):
                out += np.log(self.probabilities[j, codes[:, j]])
        return out

    def frame(self, outputs, V):
        return Frame(W=np.ascontiguousarray(self.codes.encode(outputs)), O=self.tables)


def _witten_bell(n_steps, n_types, strength):
    """Back-off weight a u / (n + a u); 1 where the context was never seen (and for a = inf)."""
    if np.isinf(strength):
        return np.ones(np.shape(n_steps))
    prior = strength * n_types
    total = n_steps + prior
    return np.divide(prior, total, out=np.ones_like(total, dtype=float), where=total > 0)


class JointEmission(EmissionModel):
    """The paper's joint output symbol, backed off hierarchically to the factorised model."""

    has_sparse = True

    def __init__(self, output_pseudocount: float, joint_smoothing: float):
        self.output_pseudocount = output_pseudocount
        self.joint_smoothing = joint_smoothing

    def fit(self, outputs, steps):
        N = steps.n_states
        self.factorised = IndependentEmission(self.output_pseudocount).fit(outputs, steps)
        codes = self.factorised.codes.encode(outputs)
        self.symbols = SymbolTable(codes, self.factorised.codes.sizes + 1)
        sym = self.symbols.encode(codes)
        R = self.symbols.n_symbols
        self.n_symbols = R
        _, first = np.unique(sym, return_index=True)
        self.symbol_rows = outputs[first]

        # state level counts C(z, w); the back-off P_ind(w | z) of every seen symbol
        Z, wt = steps.Z, steps.weight[steps.Z]
        C = np.zeros((R, N))
        np.add.at(C, (sym, Z), wt)
        n_state = C.sum(axis=0)
        self._state_steps = np.bincount(Z, minlength=N)
        self._state_types = (C > 0).sum(axis=0)
        with np.errstate(divide="ignore"):
            self._log_factorised = self.factorised.log_probability(codes[first])
        self._state_freq = np.divide(C, n_state, out=np.zeros_like(C), where=n_state > 0)

        # transition level: counts C(v, z, z', w) inside sequences, masked
        k = steps.inside()
        v, z, zn, s = steps.V[k], Z[k], Z[k + 1], sym[k]
        keep = steps.mask[v, z, zn]
        v, z, zn, s, w = v[keep], z[keep], zn[keep], s[keep], wt[k][keep]
        ctx = (v * N + z) * N + zn
        key, inverse = np.unique(ctx * np.int64(R) + s, return_inverse=True)
        inverse = inverse.ravel()
        counts = np.bincount(inverse, weights=w, minlength=len(key))
        self._ctx = key // R
        self._sym = key % R
        n_ctx_w = np.bincount(ctx, weights=w, minlength=steps.n_inputs * N * N)
        self._ctx_steps = np.bincount(ctx, minlength=steps.n_inputs * N * N)
        self._ctx_types = np.bincount(self._ctx, minlength=steps.n_inputs * N * N)
        self._ctx_shape = (steps.n_inputs, N, N)
        self._freq = counts / n_ctx_w[self._ctx]
        # pair index of each entry: the observed (input, symbol) pairs, sorted
        ent_v = self._ctx // (N * N)
        pair_key = ent_v * np.int64(R) + self._sym
        order = np.argsort(pair_key, kind="stable")
        self._order = order
        self.pairs, pair_of_entry = np.unique(pair_key[order], return_inverse=True)
        self.ptr = np.searchsorted(pair_of_entry, np.arange(len(self.pairs) + 2)).astype(np.int64)
        self.weight = 1.0
        self.set_smoothing(self.joint_smoothing)
        return self

    def set_smoothing(self, joint_smoothing: float) -> None:
        """Back-off weights for strength ``joint_smoothing`` from the stored counts.

        P(w | z) = mu(z) P_ind(w | z) + (1 - mu) C(z, w) / N(z) and the
        per-transition weights lam; ``inf`` gives mu = lam = 1, the factorised
        model alone. Keeps the output weight.
        """
        a = float(joint_smoothing)
        self.joint_smoothing = a
        mu = _witten_bell(self._state_steps, self._state_types, a)
        with np.errstate(divide="ignore"):
            log_backoff = np.log(mu) + self._log_factorised
        freq = self._state_freq
        p_z = np.exp(log_backoff) + (1 - mu) * freq
        positive = np.isfinite(log_backoff) | (freq > 0)
        self.state_probabilities = np.where(positive, np.maximum(p_z, _TABLE_FLOOR), 0.0)
        self.mu = mu
        self.lam = _witten_bell(self._ctx_steps, self._ctx_types, a).reshape(self._ctx_shape)
        self.set_weight(self.weight)

    def set_weight(self, weight):
        super().set_weight(weight)
        g = self.weight
        self.symbol_table = self.state_probabilities ** g
        self.factorised.set_weight(g)

    def kernel_model(self, T, P0):
        N, g, R = T.shape[1], self.weight, self.n_symbols
        n_pairs = len(self.pairs)
        if n_pairs * N * N > _MAX_BLOCK_CELLS:
            raise ValueError(
                f"the joint model has {n_pairs} observed (input, symbol) pairs for {N} states: "
                f"{n_pairs * N * N:,} step-matrix cells exceed the limit of "
                f"{_MAX_BLOCK_CELLS:,}. Use output_model='independent', fewer output columns "
                "or levels, or an estimator output model")
        order = self._order
        ctx = self._ctx[order]
        v, z, zn = ctx // (N * N), (ctx // N) % N, ctx % N
        s = self._sym[order]
        lam = self.lam[v, z, zn]
        backoff = lam * self.state_probabilities[s, z]
        q = backoff + (1 - lam) * self._freq[order]
        correction = T[v, z, zn] * (q ** g - backoff ** g)
        Td = np.ascontiguousarray(T * self.lam ** g)
        # one dense step matrix per observed pair, E[z] Td[v, z, z'] + C[z, z'], then the
        # blocks Td[v] used (with their own E) by every other step
        pair_v, pair_s = self.pairs // R, self.pairs % R
        blocks = self.symbol_table[pair_s][:, :, None] * Td[pair_v]
        pair_of_entry = np.repeat(np.arange(n_pairs), np.diff(self.ptr[:n_pairs + 1]))
        np.add.at(blocks, (pair_of_entry, z, zn), correction)
        blocks = np.ascontiguousarray(np.concatenate([blocks, Td]))
        return KernelModel(T, Td, P0, True, blocks, blocks.sum(axis=2))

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

    def frame(self, outputs, V):
        """Rows of O: the seen symbols' P(w | z)^g, a row of ones, then one back-off row per
        step whose tuple was never seen; W = (row of O, block)."""
        W, unseen, unseen_codes = self._indices(outputs, V)
        R, n = self.n_symbols, len(W)
        log_scale = None
        O = np.vstack([self.symbol_table, np.ones((1, self.symbol_table.shape[1]))])
        if unseen.size:
            # back-off rows: (mu prod_j P(w_j | z))^g, computed in logs, one row per step
            with np.errstate(divide="ignore"):
                logp = self.weight * (self.factorised.log_probability(unseen_codes)
                                      + np.log(self.mu))
            peak = logp.max(axis=1, keepdims=True)
            peak[~np.isfinite(peak)] = 0.0
            O = np.vstack([O, np.exp(logp - peak)])
            W[unseen, 0] = R + 1 + np.arange(unseen.size)
            log_scale = np.zeros(n)
            log_scale[unseen] = peak[:, 0]
        return Frame(W=W, O=O[None], log_scale=log_scale, unseen=unseen.size / max(n, 1))


class EstimatorEmission(EmissionModel):
    """A scikit-learn estimator on the raw outputs: a classifier or a per-state density."""

    def __init__(self, estimator):
        self.estimator = estimator
        self.is_classifier = is_classifier(estimator)
        if not self.is_classifier and not hasattr(estimator, "score_samples"):
            raise ValueError(
                f"output_model={estimator!r} is neither a classifier with predict_proba nor a "
                "density model with score_samples (such as GaussianMixture)")
        if self.is_classifier and not hasattr(estimator, "predict_proba"):
            raise ValueError(f"output_model={estimator!r} has no predict_proba")

    def fit(self, outputs, steps):
        N = steps.n_states
        Z = steps.Z
        counts = np.bincount(Z, minlength=N)
        if self.is_classifier:
            self.estimator_ = clone(self.estimator).fit(outputs, Z)
            # a state without rows here (a cross-validation fold) gets the prior of one row,
            # so its floored posterior stays a finite, small scaled likelihood
            self.prior_ = np.maximum(counts, 1) / counts.sum()
        else:
            self.estimators_ = [self._fit_density(outputs[Z == z]) if counts[z] else None
                                for z in range(N)]
        self.n_states = N
        return self

    def _fit_density(self, rows):
        est = clone(self.estimator)
        n_components = est.get_params().get("n_components")
        if isinstance(n_components, (int, np.integer)) and n_components > len(rows):
            est.set_params(n_components=len(rows))
        return est.fit(rows)

    def log_likelihood(self, outputs) -> np.ndarray:
        """log P(z | x) - log P(z) (classifier) or log p(x | z) (density), weight 1."""
        n, N = outputs.shape[0], self.n_states
        if n == 0:
            return np.zeros((0, N))
        if self.is_classifier:
            proba = np.zeros((n, N))
            classes = np.asarray(self.estimator_.classes_, dtype=np.int64)
            proba[:, classes] = self.estimator_.predict_proba(outputs)
            proba = (1 - _POSTERIOR_FLOOR) * proba + _POSTERIOR_FLOOR / N
            with np.errstate(divide="ignore"):
                out = np.log(proba) - np.log(self.prior_)
        else:
            out = np.full((n, N), -np.inf)
            for z, est in enumerate(self.estimators_):
                if est is not None:
                    out[:, z] = est.score_samples(outputs)
        bad = np.isnan(out) | np.isposinf(out)
        if bad.any():
            i = np.argwhere(bad)[0]
            raise ValueError(f"output_model gave a non-finite log-likelihood {out[i[0], i[1]]} "
                             f"at row {i[0]} (state {i[1]})")
        return out

    def frame(self, outputs, V):
        logp = self.weight * self.log_likelihood(outputs)
        peak = logp.max(axis=1, keepdims=True) if len(logp) else np.zeros((0, 1))
        peak[~np.isfinite(peak)] = 0.0
        O = np.exp(logp - peak)[None]
        W = np.arange(len(logp), dtype=np.int64)[:, None]
        return Frame(W=W, O=O, log_scale=peak[:, 0])


def make_emission(output_model, *, output_pseudocount, joint_smoothing) -> EmissionModel:
    """The emission model named by the classifier's ``output_model`` parameter."""
    if isinstance(output_model, str):
        if output_model == "joint":
            return JointEmission(output_pseudocount, joint_smoothing)
        return IndependentEmission(output_pseudocount)
    return EstimatorEmission(output_model)
