"""Every error the lab raises survives a process boundary with its message and fields.

Process pools (``lab run --jobs``, campaigns, bench/seeds.py) send a worker's exception back
pickled, and an exception is unpickled as ``cls(*args)``: an error whose constructor takes its
fields, not its message, broke the pool instead of naming the bad input.
"""

from __future__ import annotations

import pickle

import pytest

from lab.campaign.errors import CampaignError
from lab.demo.demonstrator import DemonstrationError
from lab.demo.files import DemoFileError
from lab.demo.npz_reader import NpzError
from lab.export.formats import TrajectoryFileError
from lab.pipeline import StageFailed
from lab.scenario import ScenarioError, _Problem
from lab.scenario_yaml import DocumentError

ERRORS = [
    ScenarioError("s.yaml", "task.turn_deg", "got 2000; expected at most 1080"),
    CampaignError("c.yaml", "seeds", "got -1; expected a count >= 1"),
    _Problem("turn_deg", "got 2000; expected at most 1080"),
    DocumentError("task", "got a list; expected a mapping"),
    DemoFileError("d.csv", 7, "got 'x'; expected a number"),
    DemoFileError("d.csv", None, "empty file"),
    DemonstrationError("bolt", "twist", "the nominal path leaves the joint limits"),
    NpzError("t", "shape (3,)", "shape (n,)"),
    TrajectoryFileError("t.json", "points[2]", "got NaN; expected a number"),
    StageFailed("check", "no feasible approach"),
]


@pytest.mark.parametrize("error", ERRORS, ids=lambda e: type(e).__name__)
def test_an_error_comes_back_from_a_worker_as_it_was_raised(error: Exception) -> None:
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error)
    assert str(back) == str(error)
    assert vars(back) == vars(error)
