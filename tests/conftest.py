import pytest

from app.live import free_port


@pytest.fixture(autouse=True)
def _test_server_settings(monkeypatch, request):
    """Settings every server a test builds reads from the environment, unless the test
    passes its own: Starlette's TestClient sends `Host: testserver`, a name of the
    server in tests (the Host allow-list refuses names it does not know); the live
    scene (viser) starts only for a test that looks at it (`@pytest.mark.scene`), and
    then on a free port, so tests in parallel never meet on a fixed one."""
    monkeypatch.setenv("OCS_ALLOWED_HOSTS", '["testserver"]')
    if request.node.get_closest_marker("scene") is None:
        monkeypatch.setenv("OCS_SCENE", "false")
    else:
        monkeypatch.setenv("OCS_SCENE", "true")
        monkeypatch.setenv("OCS_VISER_PORT", str(free_port()))


def _uses_a_module_fixture(item) -> bool:
    """Whether the test shares a fixture with the rest of its module (a server, a
    browser, an emulator): such a module runs on one worker, so it starts once."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return False
    return any(
        defs and defs[-1].scope in ("module", "package", "class")
        for defs in (info.name2fixturedefs.get(name) for name in info.names_closure)
    )


def pytest_collection_modifyitems(config, items):
    static = config.rootpath / "tests" / "static"
    for item in items:
        if static in item.path.parents:
            item.add_marker(pytest.mark.browser)
        callspec = getattr(item, "callspec", None)
        if callspec is not None and "qemu" in callspec.id:  # the Cortex-M3 build, under QEMU
            item.add_marker(pytest.mark.firmware)
        # With `--dist loadgroup`: the timing-sensitive tests one after another on one
        # worker (never two of them at once), a module sharing a fixture on one worker.
        if item.get_closest_marker("timing") is not None:
            item.add_marker(pytest.mark.xdist_group("timing"))
        elif _uses_a_module_fixture(item):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
