"""Shared fixtures: headless pygame, a temporary study folder."""
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")


def _shares_module_fixtures(module) -> bool:
    """Whether a test file builds module- or session-scoped fixtures (costly to build
    twice, so its tests stay on one pytest-xdist worker)."""
    import inspect

    source = inspect.getsource(module)
    return 'scope="module"' in source or 'scope="session"' in source


def pytest_collection_modifyitems(config, items):
    """For ``pytest -n 2 --dist loadgroup`` (make test): the tests of a file with module
    fixtures form one group, so those fixtures are built once; every other test is
    dealt out on its own, so that the two workers finish together (``--dist loadfile``
    left one worker idle for minutes behind the largest files)."""
    import pytest

    shared: dict = {}
    for item in items:
        module = item.module
        if module not in shared:
            shared[module] = _shares_module_fixtures(module)
        if shared[module]:
            item.add_marker(pytest.mark.xdist_group(module.__name__))
