"""parallel.scoop_map's sharing of tasks, on a stand-in for SCOOP's futures and queue.

The real SCOOP runs are in test_runs.py (SCOOP equals in-process) and
test_scoop_faults.py (a killed worker, Ctrl-C); these tests pin the bookkeeping:
every task played exactly once, results in the order of the items, the workers
taking tasks from the end while this process plays from the front, and lost
results played here.
"""

import scoop
import zmq
from scoop import _control, futures

from soldier_deap.evolution import parallel


class _Future:
    def __init__(self, func, item, lost):
        self.func, self.item, self.lost = func, item, lost
        self.value, self.deleted = None, False

    def play(self):
        if self.value is None and not self.lost:
            self.value = self.func(self.item)

    def _ended(self):
        return self.value is not None

    def result(self):
        assert self.value is not None, "result() of a future that has not ended"
        return self.value

    def _delete(self):
        self.deleted = True


class _ZmqSocket:
    def __init__(self):
        self.options = {}

    def setsockopt(self, option, value):
        self.options[option] = value


class _Socket:
    def __init__(self, queue):
        self.queue, self.socket = queue, _ZmqSocket()

    def _poll(self, milliseconds):
        self.queue.waits += 1


class _Queue:
    """Each update lets the workers finish the oldest task they hold (``slow``: only
    after this process has waited for them)."""

    def __init__(self, slow=False, broker_gone=False):
        self.sent, self.waits, self.socket, self.slow = [], 0, _Socket(self), slow
        self.broker_gone = broker_gone

    def flush(self):
        if self.broker_gone:
            raise zmq.error.Again("Resource temporarily unavailable")

    def updateQueue(self):  # noqa: N802 - SCOOP's name
        if self.slow and not self.waits:
            return
        for future in self.sent:
            if future.value is None and not future.lost:
                future.play()
                return


def _fake_scoop(monkeypatch, size, lose=(), slow=False, broker_gone=False):
    queue = _Queue(slow, broker_gone)

    def submit(func, item):
        future = _Future(func, item, lost=item in lose)
        queue.sent.append(future)
        return future

    monkeypatch.setattr(scoop, "IS_RUNNING", True, raising=False)
    monkeypatch.setattr(scoop, "SIZE", size, raising=False)
    monkeypatch.setattr(_control, "execQueue", queue)
    monkeypatch.setattr(futures, "submit", submit)
    monkeypatch.setattr(parallel, "_ON_OUR_OWN", [])
    monkeypatch.setattr(parallel, "_ABANDONED", [])
    monkeypatch.setattr(parallel, "_SENDS_BOUNDED", [])
    return queue


def test_every_task_once_in_order_workers_from_the_end(monkeypatch):
    queue = _fake_scoop(monkeypatch, size=3)
    here = []

    def play(item):
        here.append(item)
        return ("result", item)

    results = parallel.scoop_map(play, list(range(20)))
    assert results == [("result", i) for i in range(20)]
    remote = [f.item for f in queue.sent]
    assert sorted(here) == list(range(20))  # the stand-in plays remote tasks here too
    assert remote == sorted(remote, reverse=True) and remote[0] == 19
    mine = [i for i in here if i not in remote]
    assert mine == sorted(mine) and mine[0] == 0
    assert set(mine) | set(remote) == set(range(20)) and not set(mine) & set(remote)
    for _ in queue.sent:  # the workers end the tasks this process played too
        queue.updateQueue()
    parallel.scoop_map(play, [])  # which are deleted once they end
    assert all(f.deleted for f in queue.sent)
    # two workers with IN_FLIGHT tasks each never hold more than that at once
    assert len(remote) >= parallel.IN_FLIGHT * 2


def test_one_process_plays_everything(monkeypatch):
    queue = _fake_scoop(monkeypatch, size=1)
    assert parallel.scoop_map(lambda x: x * 2, range(7)) == [0, 2, 4, 6, 8, 10, 12]
    assert queue.sent == []


def test_lost_results_are_played_here_and_later_generations_too(monkeypatch, capsys):
    monkeypatch.setenv("SOLDIER_DEAP_SCOOP_STALL", "0.05")
    queue = _fake_scoop(monkeypatch, size=2, lose={9})
    results = parallel.scoop_map(lambda x: -x, list(range(10)))
    assert results == [-i for i in range(10)]
    err = capsys.readouterr().err
    assert "SCOOP: 1 evaluation tasks lost, no result for" in err
    assert "this process plays them, and every later generation, itself" in err
    assert parallel._ON_OUR_OWN
    sent = len(queue.sent)
    assert parallel.scoop_map(lambda x: x + 1, [1, 2, 3]) == [2, 3, 4]
    assert len(queue.sent) == sent  # nothing more sent to the workers


def test_a_lazy_sequence_is_read_an_item_at_a_time(monkeypatch):
    _fake_scoop(monkeypatch, size=2)
    made = []

    class Lazy:
        def __len__(self):
            return 6

        def __getitem__(self, index):
            made.append(index)
            return index

    from collections.abc import Sequence

    Sequence.register(Lazy)
    assert parallel.scoop_map(lambda x: x * x, Lazy()) == [0, 1, 4, 9, 16, 25]
    assert set(made) == set(range(6))  # each item made when it was needed
    assert made[0] == 5  # the first task sent is made first


def test_at_the_end_this_process_plays_what_the_workers_have_not_begun(monkeypatch):
    # Workers that answer only once this process waits: it plays every task itself
    # but the one each worker is taken to be playing, and keeps the same results.
    queue = _fake_scoop(monkeypatch, size=3, slow=True)
    results = parallel.scoop_map(lambda x: x + 100, list(range(12)))
    assert results == [i + 100 for i in range(12)]
    from_workers = [f for f in queue.sent if f._ended() and f not in parallel._ABANDONED]
    assert len(from_workers) == 2  # two workers, one task each
    assert len(parallel._ABANDONED) == len(queue.sent) - 2


def test_a_broker_that_takes_nothing_costs_the_generation_not_the_run(monkeypatch, capsys):
    # sends are bounded (a send to an ended broker would block for ever), and a send
    # that times out makes this process play the generation and every later one
    queue = _fake_scoop(monkeypatch, size=2, broker_gone=True)
    assert parallel.scoop_map(lambda x: x * 3, list(range(5))) == [0, 3, 6, 9, 12]
    assert queue.socket.socket.options[zmq.SNDTIMEO] == parallel.SEND_TIMEOUT_MS
    assert "SCOOP: the broker took no task for 10 s" in capsys.readouterr().err
    assert parallel._ON_OUR_OWN
    assert parallel.scoop_map(lambda x: x - 1, [4, 5]) == [3, 4]
