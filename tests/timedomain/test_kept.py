"""The byte-bounded cache of the event engine (timedomain/friction.py ``_Kept``): which
entries it drops for room, against a model of its policy written out here by search
(the least recently used entry by a scan of every entry's last use, else a scattered
one), over random sequences of puts, look-ups and re-charges."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

import ve_circuits.timedomain.friction as friction


class _Model:
    """The policy by brute force: every look-up and put stamps a tick; a victim is the
    entry with the oldest stamp when that is older than ``len`` look-ups, else the entry
    at a multiplicative hash of a running count in insertion order."""

    def __init__(self, limit: int) -> None:
        self.limit, self.entries, self.stamp, self.tick = limit, {}, {}, 0
        self.count = itertools.count(1)

    def used(self) -> int:
        return sum(self.entries.values())

    def victim(self):
        oldest = min(self.entries, key=lambda k: self.stamp[k])
        if self.tick - self.stamp[oldest] > len(self.entries):
            return oldest
        keys = list(self.entries)
        return keys[(next(self.count) * 2654435761) % len(keys)]

    def room(self, nbytes: int, keep=None) -> list:
        gone = []
        while len(self.entries) > (keep in self.entries) and self.used() + nbytes > self.limit:
            old = self.victim()
            if old == keep:
                old = next(k for k in self.entries if k != keep)
            del self.entries[old]
            gone.append(old)
        return gone

    def put(self, key, nbytes: int) -> list:
        self.entries.pop(key, None)
        gone = self.room(nbytes)
        self.tick += 1
        self.entries[key] = nbytes
        self.stamp[key] = self.tick
        return gone

    def get(self, key) -> bool:
        if key not in self.entries:
            return False
        self.tick += 1
        self.stamp[key] = self.tick
        return True

    def charge(self, key, nbytes: int) -> list:
        if key not in self.entries:
            return []
        self.entries[key] = 0
        gone = self.room(nbytes, keep=key)
        self.entries[key] = nbytes
        return gone


_ops = st.lists(st.tuples(st.sampled_from(["put", "get", "charge"]), st.integers(0, 11),
                          st.integers(1, 40)), min_size=1, max_size=120)


def test_property_the_cache_drops_what_its_policy_says(monkeypatch):
    @settings(max_examples=200, deadline=None)
    @given(st.integers(20, 120), _ops)
    def check(limit, ops):
        monkeypatch.setattr(friction, "_EVICTIONS", itertools.count(1))
        kept, model = friction._Kept(limit), _Model(limit)
        for op, key, nbytes in ops:
            if op == "put":
                assert kept.put(key, f"value {key}", nbytes) == model.put(key, nbytes)
            elif op == "get":
                assert (kept.get(key) is not None) == model.get(key)
            else:
                assert kept.charge(key, nbytes) == model.charge(key, nbytes)
            assert list(kept) == list(model.entries)
            assert kept.used == model.used()

    check()


def test_a_full_cache_drops_the_entry_not_asked_for_longest():
    """Three 10-byte entries in a 30-byte cache, the first asked for four times: a fourth
    entry drops the second (by hand: put at tick 2, not asked for since; the cache is
    at tick 7, more than its 3 entries' look-ups later), and the look-ups kept the first."""
    kept = friction._Kept(30)
    for key in range(3):
        assert kept.put(key, key, 10) == []
    for _ in range(4):
        kept.get(0)
    assert kept.put(3, 3, 10) == [1]
    assert sorted(kept) == [0, 2, 3] and kept.used == 30 and kept.dropped == 1


def test_rebuilt_counts_only_the_dropped_entries_asked_for_again():
    """What the bound cost is the entries made again, not the ones dropped.  By hand, each
    drop the least recently used (more than 3 look-ups ago, so never the scattered pick):
    the cache of the test above drops 1 for 3 (tick 2, now 7); 1 put again is a rebuild
    and drops 2 (tick 3, now 8); after four look-ups of 3 and 1 (ticks 10-13), 4 a new
    entry drops 0 (tick 7) and is no rebuild; 1 put once more, in the cache, is
    replaced, no rebuild either."""
    kept = friction._Kept(30)
    for key in range(3):
        kept.put(key, key, 10)
    for _ in range(4):
        kept.get(0)
    assert kept.put(3, 3, 10) == [1] and kept.rebuilt == 0
    assert kept.put(1, 1, 10) == [2] and kept.rebuilt == 1
    for key in (3, 1, 3, 1):
        kept.get(key)
    assert kept.put(4, 4, 10) == [0] and kept.rebuilt == 1 and kept.dropped == 3
    assert kept.put(1, 1, 10) == [] and kept.rebuilt == 1 and kept.built == 7
