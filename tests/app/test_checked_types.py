"""What app.responses spells out for the type checker (under TYPE_CHECKING) stays what
it makes at run time."""

from __future__ import annotations

import inspect
from typing import get_args

from app import responses
from sim.montecarlo import OBJECTIVES


def test_the_objective_literal_names_every_objective():
    assert get_args(responses.Objective) == tuple(OBJECTIVES)
    spelled = 'Objective = Literal["' + '", "'.join(OBJECTIVES) + '"]'
    assert spelled in inspect.getsource(responses)
