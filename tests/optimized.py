"""Session cache of optimized built-in scenarios, shared by the tests that need them."""

from __future__ import annotations

import functools

from pipeline.predict.strategy import Prediction, predict
from pipeline.scenario.reader import load_scenario

BUILTIN = ("walk", "push-250", "push-500", "climb-0.5", "pickup-250")


@functools.cache
def optimized(name: str, body: str | None = None) -> Prediction:
    """The scenario optimized with its default settings (computed once per test session); ``body``: on that
    body model instead of the scenario's (``gaitzmp run --body``)."""
    return predict(load_scenario(name, body=body))
