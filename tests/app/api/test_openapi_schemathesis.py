"""schemathesis over the app's own OpenAPI, against a real server on loopback:
no 5xx for any generated request, and responses match their documented schemas."""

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
