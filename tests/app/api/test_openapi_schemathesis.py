"""schemathesis over the app's own OpenAPI, against a real server on loopback:
no 5xx for any generated request, and responses match their documented schemas."""

import sqlite3

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error, response_schema_conformance

from app.main import create_app
from app.settings import Settings
from tests.live_server import serve


@pytest.fixture(scope="module")
def live_server(tmp_path_factory):
    # Generated bodies ask for studies of up to a million flights; cap them (a 422
    # beyond) so the fuzzing stays a fuzzing and not a load test.
    db = tmp_path_factory.mktemp("schemathesis") / "ocs.sqlite3"
    with serve(db, max_study_flights=500) as url:
        yield url
    # What the generated requests created (past validation: the schema has the bounds),
    # for the README; `pytest -s` shows it.
    with sqlite3.connect(db) as rows:
        made = {
            t: rows.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
            for t in ("configs", "runs", "studies", "pushes")
        }
    print(f"schemathesis created {made}")


# The schema comes from the app object itself (the server serves the same document).
SCHEMA = schemathesis.openapi.from_dict(create_app(Settings()).openapi())
OPERATIONS = [result.ok() for result in SCHEMA.get_all_operations()]


# The self-test writes the unit and restores it, 40 times over: the slow tier.
_SLOW = {"POST /api/v1/device/self-test"}


@pytest.mark.parametrize(
    "operation",
    [pytest.param(op, marks=[pytest.mark.slow] if op.label in _SLOW else []) for op in OPERATIONS],
    ids=[op.label for op in OPERATIONS],
)
def test_no_server_errors_and_responses_match_the_schema(live_server, operation):
    @given(case=operation.as_strategy())
    @settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
    def check(case):
        case.call_and_validate(
            base_url=live_server, checks=[not_a_server_error, response_schema_conformance]
        )

    check()


# Each request's documented example: accepted as it is, so the contract test reaches
# past validation (a simulation, a configuration, a run, a study, a tuning made).
EXAMPLES = [(op, strategy) for op in OPERATIONS for strategy in op.get_strategies_from_examples()]


@pytest.mark.parametrize(("operation", "strategy"), EXAMPLES, ids=[op.label for op, _ in EXAMPLES])
def test_the_documented_examples_are_accepted(live_server, operation, strategy):
    @given(case=strategy)
    @settings(max_examples=1, deadline=None, suppress_health_check=list(HealthCheck))
    def check(case):
        response = case.call(base_url=live_server)
        assert response.status_code < 300, response.text
        case.validate_response(response, checks=[response_schema_conformance])

    check()
    assert len(EXAMPLES) >= 6  # simulate, pitch, configs, runs, montecarlo, tuning
