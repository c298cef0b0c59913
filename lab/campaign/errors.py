"""The campaign's bad-input error: one line naming file, key path, value and expectation."""

from __future__ import annotations

from pathlib import Path


class CampaignError(ValueError):
    """Bad campaign input: ``file: key.path: problem (got value; expected ...)``."""

    def __init__(self, file: str | Path, path: str, problem: str) -> None:
        self.file = str(file)
        self.path = path
        self.problem = problem
        where = f"{self.file}: {path}" if path else self.file
        super().__init__(f"{where}: {problem}")
