import matplotlib

matplotlib.use("Agg")

import pytest

from ocpstab.models import jellyfish


@pytest.fixture(scope="session")
def jelly():
    return jellyfish()


PAPER = {"m": 1.0, "b": 1.0, "a": 1.0, "vo": 0.0, "vt": 20.0, "T": 10.0}
