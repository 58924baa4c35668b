"""Suite-wide options: `--robot-port URL` enables the tests marked `robot` (a real robot attached).

It lives at the top of tests/ so the option is known whichever folder pytest starts in.
"""

from __future__ import annotations

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--robot-port", default=None,
                     help="serial URL of a real robot, e.g. /dev/ttyUSB0; enables 'robot' tests")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--robot-port"):
        return
    skip = pytest.mark.skip(reason="needs a real robot: pass --robot-port URL")
    for item in items:
        if "robot" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def robot_port(request: pytest.FixtureRequest) -> str:
    return request.config.getoption("--robot-port")
