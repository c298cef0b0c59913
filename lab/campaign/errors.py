"""The campaign's bad-input error: one line naming file, key path, value and expectation."""

from __future__ import annotations

from lab.scenario import ScenarioError


class CampaignError(ScenarioError):
    """Bad campaign input: ``file: key.path: problem (got value; expected ...)``.

    The scenario error's form and handling (one ``error:`` line, exit 2), under its own name so
    that a caller can tell a bad campaign file from a bad scenario file it names.
    """
