"""Join the parts of one instant by header stamp, ROS-free.

The markers node draws one picture per sensor set from several topics that
carry the set's stamp (``attitude`` and ``actuators/state``; in lock-step also
``attitude/setpoint``, which the trajectory stamps with the same sim time).
:class:`StampJoin` holds the parts per stamp and releases a set

* as soon as every *needed* part with that stamp is there (lock-step: the same
  picture whatever order the messages came in), or
* when the trigger part of a newer stamp arrives first (a part lost or late:
  the set goes out with the newest value of each missing part, counted as
  ``incomplete``), so the view never stalls behind a lost message.

Parts that are not needed are taken at their newest value (real time: the
setpoint stream has its own clock).  Sets are released in stamp order; a
trigger with the stamp of the last released set (the plant re-offering set 0)
is reported as a repeat; anything older is dropped and counted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class JoinedSet:
    """One released instant.

    Attributes
    ----------
    stamp_ns : int
        The set's stamp, ns.
    parts : dict
        Each part's value (None when never seen).
    complete : bool
        Whether every needed part carried the set's stamp.
    """

    stamp_ns: int
    parts: dict[str, Any]
    complete: bool


class StampJoin:
    """Parts joined by stamp.

    Parameters
    ----------
    parts : sequence of str
        Every part name; the first is the trigger (one per set: no set without it).
    needed : sequence of str
        Parts that must carry the set's own stamp (the trigger is always needed).
    depth : int
        Stamps held at most per part (older ones are forgotten).
    """

    def __init__(self, parts, needed=(), depth: int = 50):
        self.parts = tuple(parts)
        if not self.parts:
            raise ValueError('a join needs at least its trigger part')
        unknown = set(needed) - set(self.parts)
        if unknown:
            raise ValueError(f'needed parts {sorted(unknown)} are not among {self.parts}')
        self.trigger = self.parts[0]
        self.needed = (self.trigger,) + tuple(p for p in self.parts[1:] if p in needed)
        self.depth = depth
        self._held: dict[str, dict[int, Any]] = {p: {} for p in self.parts}
        self._newest: dict[str, tuple[int, Any] | None] = {p: None for p in self.parts}
        self.last_released: int | None = None
        self.counts = {'released': 0, 'incomplete': 0, 'repeated': 0, 'dropped_old': 0}

    @property
    def waiting(self) -> bool:
        """Whether a set's trigger is held, waiting for a needed part of its stamp."""
        return bool(self._held[self.trigger])

    def add(self, part: str, stamp_ns: int, value: Any) -> list[JoinedSet] | None:
        """Add one part; returns the sets it releases (oldest first), or None for a repeat of the last set.

        Raises
        ------
        KeyError
            For a part name the join does not know.
        """
        if part not in self._held:
            raise KeyError(f'unknown part {part!r} (parts: {self.parts})')
        if self._newest[part] is None or stamp_ns >= self._newest[part][0]:
            self._newest[part] = (stamp_ns, value)
        if self.last_released is not None and stamp_ns <= self.last_released:
            if part == self.trigger and stamp_ns == self.last_released:
                self.counts['repeated'] += 1
                return None
            if part == self.trigger:
                self.counts['dropped_old'] += 1
            return []
        held = self._held[part]
        held[stamp_ns] = value
        while len(held) > self.depth:
            del held[min(held)]
        return self._release(stamp_ns if part == self.trigger else None)

    def _release(self, trigger_stamp: int | None) -> list[JoinedSet]:
        out = []
        for stamp in sorted(self._held[self.trigger]):
            complete = all(stamp in self._held[p] for p in self.needed)
            overtaken = trigger_stamp is not None and stamp < trigger_stamp
            if not (complete or overtaken):
                break          # sets go out in stamp order: wait for this one
            parts = {}
            for p in self.parts:
                if stamp in self._held[p]:
                    parts[p] = self._held[p][stamp]
                else:
                    newest = self._newest[p]
                    parts[p] = newest[1] if newest is not None else None
            out.append(JoinedSet(stamp, parts, complete))
            self.counts['released'] += 1
            self.counts['incomplete'] += not complete
            self.last_released = stamp
            for p in self.parts:
                for s in [s for s in self._held[p] if s <= stamp]:
                    del self._held[p][s]
        return out
