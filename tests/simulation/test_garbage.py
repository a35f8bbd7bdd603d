"""The simulator holds Python's garbage collector to the gaps between steps
(simulation/simulator.py, garbage_between_steps)."""

import gc

import pytest

from muacp.simulation.simulator import garbage_between_steps


@pytest.fixture
def collector():
    was = gc.isenabled()
    yield
    gc.enable() if was else gc.disable()


def test_automatic_collection_is_off_inside_and_restored_after(collector):
    gc.enable()
    with garbage_between_steps() as between_steps:
        assert not gc.isenabled()
        between_steps()
    assert gc.isenabled()
    gc.disable()  # a caller who turned it off keeps it off
    with garbage_between_steps():
        pass
    assert not gc.isenabled()


def test_the_collector_comes_back_when_a_step_raises(collector):
    gc.enable()
    with pytest.raises(RuntimeError), garbage_between_steps():
        raise RuntimeError("a plant failed")
    assert gc.isenabled()


def test_a_cycle_made_in_a_step_is_freed_between_steps(collector):
    import weakref

    class Node:
        pass

    gc.enable()
    with garbage_between_steps() as between_steps:
        a, b = Node(), Node()
        a.other, b.other = b, a  # a reference cycle: only the collector frees it
        probe = weakref.ref(a)
        del a, b
        assert probe() is not None  # automatic collection is off
        between_steps()
        assert probe() is None
