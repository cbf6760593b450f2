"""A user's estimator given by object, class path or ``module:Class``."""

from __future__ import annotations

import importlib
import inspect

from sklearn.base import clone

from ._method import Method


def user_method(spec, random_state=0, builtin_names=()) -> Method:
    """A user estimator: an object, a class name in sklearn, or ``module:Class``.

    Only scikit-learn classifiers are accepted (``sklearn.base.is_classifier``
    of an instance): a dotted path naming a function, a transformer or a class
    that cannot be created without arguments is a ``ValueError`` saying so.
    Naming a class path runs code: its module is imported (which runs that
    module's top-level code, as any ``import`` does) and the class is created
    without arguments. Nothing else named by it is called. Give only modules
    you trust, as you would to ``python -c "import module"``.

    Parameters
    ----------
    spec : str or estimator
        ``package.module.Class``, ``module:Class`` or an estimator object
        (cloned).
    random_state : int, default=0
        Given to the estimator when it has a ``random_state`` parameter.
    builtin_names : sequence of str, default=()
        Named in the message for a name that is not a class path.

    Returns
    -------
    method : Method
        A sequence model (``sequence_ids`` requested in fit and prediction)
        when its ``fit`` takes ``sequence_ids``.

    Raises
    ------
    ValueError
        With one line saying what is wrong with ``spec``.

    Examples
    --------
    >>> from skautomata.benchmark._user_methods import user_method
    >>> m = user_method("sklearn.tree.DecisionTreeClassifier", random_state=3)
    >>> m.name, m.estimator.random_state, m.sequence
    ('DecisionTreeClassifier', 3, False)
    """
    from sklearn.base import is_classifier

    hint = "give a scikit-learn classifier class such as sklearn.ensemble.RandomForestClassifier"
    if isinstance(spec, str):
        modname, _, clsname = spec.rpartition(":") if ":" in spec else spec.rpartition(".")
        if not modname:
            raise ValueError(
                f"unknown method {spec!r}: use one of {', '.join(builtin_names)}, "
                "a dotted class path such as sklearn.ensemble.RandomForestClassifier, "
                "or module:Class")
        try:
            cls = getattr(importlib.import_module(modname), clsname)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"cannot import method {spec!r}: {exc}") from None
        if not inspect.isclass(cls) or not all(
                callable(getattr(cls, m, None)) for m in ("fit", "predict", "get_params")):
            what = "class" if inspect.isclass(cls) else type(cls).__name__
            raise ValueError(f"method {spec!r} is a {what}, not a scikit-learn classifier; "
                             f"{hint}")
        try:
            est = cls()
        except Exception as exc:  # noqa: BLE001 - a required argument, a failing constructor
            raise ValueError(f"method {spec!r} cannot be created without arguments "
                             f"({type(exc).__name__}: {exc}); {hint}") from None
        name = clsname
    else:
        name = type(spec).__name__
        try:
            est = clone(spec)
        except TypeError:
            raise ValueError(f"method object {name} is not a scikit-learn estimator; "
                             f"{hint}") from None
    try:
        classifier = is_classifier(est)
    except Exception:  # noqa: BLE001 - not an estimator at all
        classifier = False
    if not classifier:
        label = repr(spec) if isinstance(spec, str) else f"object {name}"
        raise ValueError(f"method {label} is not a classifier "
                         f"(sklearn.base.is_classifier is False); {hint}")
    if "random_state" in est.get_params():
        est.set_params(random_state=random_state)
    sequence = "sequence_ids" in inspect.signature(est.fit).parameters
    if sequence:
        for what in ("fit", "predict", "predict_proba"):
            setter = getattr(est, f"set_{what}_request", None)
            if setter is not None:
                est = setter(sequence_ids=True)
    return Method(name, est, sequence=sequence, over_time=sequence,
                  description=f"user estimator {name}")
