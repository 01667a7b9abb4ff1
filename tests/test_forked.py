"""split_map: the answers of one process, from two where a second core is free, whatever befalls the child."""

from __future__ import annotations

import os
import threading
import time

import pytest

from aerocover import forked
from aerocover.stopping import set_threads
from tests.helpers import child_pids

PARENT = os.getpid()
two_cores = pytest.mark.skipif(forked.cores() < 2, reason="one core: split_map forks no child")


def square_where(x: int) -> tuple[int, int]:
    return x * x, os.getpid()


def slow_square_where(x: int) -> tuple[int, int]:
    time.sleep(0.005)
    return x * x, os.getpid()


@two_cores
def test_the_items_are_shared_with_a_child_and_the_answers_come_in_order():
    got = forked.split_map(slow_square_where, range(40))
    assert [v for v, _ in got] == [x * x for x in range(40)]
    assert got[0][1] == PARENT  # the first here, before the fork
    assert {pid for _, pid in got} - {PARENT}  # a child took some


@two_cores
def test_the_child_takes_more_where_this_process_is_slower():
    got = forked.split_map(slower_here, range(40))
    assert [v for v, _ in got] == [x * x for x in range(40)]
    assert sum(pid != PARENT for _, pid in got) >= 30


def slower_here(x: int) -> tuple[int, int]:
    time.sleep(0.02 if os.getpid() == PARENT else 0.002)
    return x * x, os.getpid()


def test_few_items_or_one_thread_stay_in_this_process():
    assert {pid for _, pid in forked.split_map(square_where, range(forked.MIN_ITEMS - 1))} == {PARENT}
    set_threads(1)
    try:
        assert forked.cores() == 1
        assert {pid for _, pid in forked.split_map(square_where, range(20))} == {PARENT}
    finally:
        set_threads(None)


def dies_in_a_child(x: int) -> int:
    if os.getpid() != PARENT:
        os._exit(9)
    return -x


def does_not_pickle_in_a_child(x: int):
    return threading.Lock() if os.getpid() != PARENT else x


@two_cores
@pytest.mark.parametrize("func, want", [(dies_in_a_child, [-x for x in range(12)]),
                                        (does_not_pickle_in_a_child, list(range(12)))])
def test_a_child_that_fails_leaves_its_items_to_the_parent(func, want):
    assert forked.split_map(func, range(12)) == want


def fails_here(x: int) -> int:
    if os.getpid() != PARENT:
        time.sleep(0.05)  # the child is slow: this process gets items to fail on
    elif x > 0:
        raise ValueError("no")
    return x


@two_cores
def test_a_parent_that_fails_takes_its_child_with_it():
    before = child_pids(PARENT)
    with pytest.raises(ValueError):
        forked.split_map(fails_here, range(12))
    assert child_pids(PARENT) == before  # no child is left, running or unreaped
