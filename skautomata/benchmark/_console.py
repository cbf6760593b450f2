"""The main job's console: a progress bar or progress lines, and each warning once."""

from __future__ import annotations

import re
import sys

#: "method: SomeWarning: message", as the runner passes a fold's warnings on.
_METHOD_CATEGORY = re.compile(r"^([\w.-]+: \w*Warning): ")


class Console:
    """Progress bar (tqdm, on a terminal), progress lines (otherwise) and warnings once each."""

    def __init__(self, quiet):
        self.quiet = quiet
        self.bar_on = not quiet and sys.stderr.isatty()
        self.bar = None
        self.printed = {}
        self.repeats = {}

    @property
    def lines(self):
        """Whether the one-line-per-task log is wanted (no bar, not quiet)."""
        return not self.quiet and not self.bar_on

    def start(self, total):
        from tqdm.auto import tqdm

        # smoothing=0: the time left from the average rate since the start, steadier
        # than a moving average over tasks of very different lengths
        self.bar = tqdm(total=total, disable=not self.bar_on, unit="task", smoothing=0.0,
                        dynamic_ncols=True, file=sys.stderr, leave=True)
        return self.bar

    def phase(self, text):
        if self.bar is not None and self.bar_on:
            self.bar.set_description(text)
        elif self.lines:
            print(text, file=sys.stderr, flush=True)

    def say(self, text):
        """A line on stderr (unless quiet), without breaking the bar."""
        if self.quiet:
            return
        self.write(text)

    def write(self, text):
        if self.bar is not None and self.bar_on:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def showwarning(self, message, category, filename, lineno, file=None, line=None):
        """``warnings.showwarning``: one clean line per kind of warning, even when quiet.

        A method's warnings of one category ("selector: UncertainSelectionWarning: ...",
        raised in many folds with different numbers and names) are one kind: the first
        is printed, and :attr:`warnings` says how many folds raised more of it.
        """
        text = str(message).strip().splitlines()
        text = text[0] if text else category.__name__
        kind = _METHOD_CATEGORY.match(text)
        # "90% of ..." and "95% of ...": one warning
        key = kind.group(1) if kind else re.sub(r"\d+(\.\d+)?", "#", text)
        if key in self.printed:
            self.repeats[key] = self.repeats.get(key, 0) + 1
            return
        self.printed[key] = text
        self.write(f"skautomata benchmark: warning: {text}")

    @property
    def warnings(self):
        """Each kind of warning once, its first message, with how many more there were."""
        return [text + (f" (and {self.repeats[key]} more like it)" if key in self.repeats
                        else "")
                for key, text in self.printed.items()]

    def close(self):
        if self.bar is not None:
            self.bar.close()
