"""The one error type the engine raises for bad input."""
from __future__ import annotations


class InvalidInput(ValueError):
    """Input that the engine refuses, with the offending field and why.

    ``field`` is a dotted path into the caller's request (``"network.edges[3]"``, ``"pattern.clusters"``)
    so that the service can answer HTTP 422 naming it; ``reason`` is a sentence for a person.
    """

    def __init__(self, field: str, reason: str):
        super().__init__(f"{field}: {reason}")
        self.field = field
        self.reason = reason
