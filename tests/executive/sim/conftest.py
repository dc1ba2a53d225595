import pytest

from tests.executive.sim.client import Gcs


@pytest.fixture
def gcs_for():
    """A plain pymavlink ground station on a simulator; closed after the test."""
    made = []

    def make(sim):
        g = Gcs(sim.transport.address[1])
        made.append(g)
        return g

    yield make
    for g in made:
        g.close()
