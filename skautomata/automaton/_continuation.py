"""Batches that continue the sequences of the batch before: ``partial_fit``'s carried rows.

:class:`BatchContinuation` is a mixin of the classifier: the last labelled
row of each sequence is carried into the next ``partial_fit``, so that the
transition from it into the new batch is counted, and the carried rows' own
counts are taken away again.
"""

from __future__ import annotations

import numpy as np

from ._identification import count_steps
from .output_models import LabelledSteps


class BatchContinuation:
    """Mixin of the automaton: counts of a batch whose sequences may continue earlier ones."""

    @staticmethod
    def _last_rows(X, y_code, layout):
        """The last row of each sequence whose last step is labelled, carried into the next
        partial_fit."""
        ends = layout.starts[1:][layout.starts[1:] > layout.starts[:-1]] - 1
        labels = layout.labels[layout.starts[1:] > layout.starts[:-1]]
        known = y_code[ends] >= 0
        return labels[known], X[ends[known]], y_code[ends[known]]

    @staticmethod
    def _first_rows(X, y_code, layout):
        """The first row of each sequence: what a batch before it may continue."""
        firsts = layout.starts[:-1][layout.starts[1:] > layout.starts[:-1]]
        labels = layout.labels[layout.starts[1:] > layout.starts[:-1]]
        return labels, X[firsts], y_code[firsts]

    def _continued_counts(self, spec, X, y_code, layout, mask, tail):
        """Counts of a batch whose sequences may continue those of ``tail`` (the last rows
        of the batch before, :meth:`_last_rows`; None: none continues).

        Each continued sequence gets its carried last row in front, so that the
        transition into the batch is counted; the carried rows' own counts (their
        state, output and start) are then taken away again.
        """
        where = {} if tail is None else {label: i for i, label in enumerate(tail[0].tolist())}
        carried = [where.get(label) for label in layout.labels.tolist()]
        levels = spec.takes_levels
        if all(c is None for c in carried):
            return self._batch_counts(spec, X, y_code, layout.starts, mask, levels)
        rows, codes, lengths, lone = [], [], [], []
        for s, c in enumerate(carried):
            part = slice(layout.starts[s], layout.starts[s + 1])
            if c is not None:
                rows.append(tail[1][c:c + 1])
                codes.append(tail[2][c:c + 1])
                lone.append(c)
            rows.append(X[part])
            codes.append(y_code[part])
            lengths.append(layout.starts[s + 1] - layout.starts[s] + (c is not None))
        starts = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        joined = self._batch_counts(spec, np.concatenate(rows), np.concatenate(codes), starts,
                                    mask, levels)
        lone = np.asarray(lone)
        alone = self._batch_counts(spec, tail[1][lone], tail[2][lone],
                                   np.arange(len(lone) + 1, dtype=np.int64), mask, levels)
        return None if joined is None else joined + -alone

    def _batch_counts(self, spec, X, y_code, starts, mask, levels):
        steps = LabelledSteps(Z=y_code, V=self._encode_inputs(X, levels), starts=starts,
                              weight=np.ones(len(self.classes_)), mask=mask)
        return count_steps(spec, self._outputs(X), steps)
