"""Shared pytest setup: a small thread count on the 2-core CI machine, and the shared fixtures."""

import pytest
import torch

from tests.helpers import tiny_plan, tiny_spec

torch.set_num_threads(2)


@pytest.fixture
def cache_dir(tmp_path):
    """A dataset cache folder that does not exist yet."""
    return tmp_path / "cache"


@pytest.fixture(scope="session")
def make_spec():
    """:func:`tests.helpers.tiny_spec`: a 16-class site with one line of 8 sensors."""
    return tiny_spec


@pytest.fixture(scope="session")
def make_plan():
    """:func:`tests.helpers.tiny_plan`: a data plan on that site."""
    return tiny_plan
