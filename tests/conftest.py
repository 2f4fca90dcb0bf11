import pytest


@pytest.fixture(autouse=True)
def _testclient_host(monkeypatch):
    """Starlette's TestClient sends `Host: testserver`: a name of the server in tests
    (the Host allow-list refuses names it does not know)."""
    monkeypatch.setenv("OCS_ALLOWED_HOSTS", '["testserver"]')
