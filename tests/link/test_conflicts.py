"""SourceConflicts against a plain reference of its rule, over random arrivals and trusts.

The tracker answers its usual case (a key one peer alone speaks for) at once; this holds it,
verdict by verdict, and its conflicts and trusts after every step, to the rule written out
in full (conflicts.py's docstring): order of arrival decides, a conflict is the older source
speaking again after the newer one first spoke, at most `max` sources remembered per key.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.link.conflicts import SourceConflict, SourceConflicts, Verdict

Key = tuple[int, int]


class Reference:
    def __init__(self, max_sources: int) -> None:
        self.max, self.order = max_sources, 0
        self.sources: dict[Key, dict[str, list[int]]] = {}  # peer -> [first, last]
        self.conflicted: dict[Key, tuple[str, ...]] = {}
        self.trusted: dict[Key, str] = {}

    def observe(self, key: Key, peer: str) -> Verdict:
        if key in self.trusted:
            return Verdict.OK if peer == self.trusted[key] else Verdict.REFUSED
        self.order += 1
        sources = self.sources.setdefault(key, {})
        if peer not in sources:
            if len(sources) >= self.max:
                del sources[min(sources, key=lambda p: sources[p][1])]
            sources[peer] = [self.order, self.order]
        sources[peer][1] = self.order
        if key in self.conflicted:
            if peer not in self.conflicted[key]:
                self.conflicted[key] += (peer,)
            return Verdict.OK
        mine = sources[peer]
        for other, theirs in sources.items():
            if other == peer:
                continue
            older, newer = (mine, theirs) if mine[0] < theirs[0] else (theirs, mine)
            if older[1] > newer[0]:
                self.conflicted[key] = (other, peer)
                return Verdict.NEW_CONFLICT
        return Verdict.OK

    def trust(self, key: Key, peer: str) -> None:
        self.trusted[key] = peer
        self.conflicted.pop(key, None)
        self.sources.pop(key, None)


steps = st.lists(
    st.tuples(
        st.sampled_from(["observe"] * 12 + ["trust"]),
        st.sampled_from([(1, 191), (2, 191), (1, 1)]),
        st.sampled_from(["a", "a", "a", "b", "c"]),
    ),
    max_size=60,
)


@settings(max_examples=500, deadline=None)
@given(steps, st.integers(1, 3))
def test_the_tracker_follows_the_rule(seq: list[tuple[str, Key, str]], max_sources: int) -> None:
    tracker, ref = SourceConflicts(max_sources), Reference(max_sources)
    for what, key, peer in seq:
        if what == "trust":
            tracker.trust(key, peer)
            ref.trust(key, peer)
        else:
            assert tracker.observe(key, peer) is ref.observe(key, peer)
        want = [SourceConflict(k, peers) for k, peers in ref.conflicted.items()]
        assert sorted(tracker.conflicts(), key=repr) == sorted(want, key=repr)
        assert all(tracker.trusted(k) == p for k, p in ref.trusted.items())
        claimed = {k[0] for k in ref.conflicted}
        assert tracker.conflicted_systems() == claimed
        for system in (1, 2, 3):
            assert tracker.unconflicted(system) is (system not in claimed)
            assert tracker.conflicted(system) is (system in claimed)


def test_a_steady_source_then_a_second_one_that_keeps_speaking_is_a_conflict() -> None:
    tracker = SourceConflicts()
    key = (1, 191)
    assert [tracker.observe(key, "a") for _ in range(3)] == [Verdict.OK] * 3
    assert tracker.observe(key, "b") is Verdict.OK  # a restart, so far
    assert tracker.observe(key, "a") is Verdict.NEW_CONFLICT  # the older speaks again
    assert tracker.observe(key, "a") is Verdict.OK and tracker.key_conflicted(key)
