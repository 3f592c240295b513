"""Joining a set's parts by stamp: complete sets, lost parts, repeats, order."""

import pytest

from tvc_viz.stamp_join import StampJoin


def stamps(released):
    return [(s.stamp_ns, s.complete) for s in released]


def test_a_set_waits_for_its_needed_parts_in_any_order():
    j = StampJoin(['attitude', 'actuators', 'setpoint'], needed=['actuators', 'setpoint'])
    assert j.add('setpoint', 20, 's20') == []
    assert j.add('attitude', 20, 'a20') == []
    out = j.add('actuators', 20, 'x20')
    assert stamps(out) == [(20, True)]
    assert out[0].parts == {'attitude': 'a20', 'actuators': 'x20', 'setpoint': 's20'}
    # the trigger last
    j.add('actuators', 40, 'x40')
    j.add('setpoint', 40, 's40')
    assert stamps(j.add('attitude', 40, 'a40')) == [(40, True)]


def test_unneeded_parts_are_the_newest_value():
    j = StampJoin(['truth', 'setpoint'])
    assert j.add('truth', 20, 't20')[0].parts == {'truth': 't20', 'setpoint': None}
    j.add('setpoint', 999, 's999')
    out = j.add('truth', 40, 't40')
    assert out[0].parts['setpoint'] == 's999' and out[0].complete


def test_a_newer_trigger_releases_an_incomplete_set_first():
    j = StampJoin(['truth', 'setpoint'], needed=['setpoint'])
    j.add('setpoint', 0, 's0')
    assert not j.waiting
    assert j.add('truth', 20, 't20') == [] and j.waiting        # its setpoint is lost
    out = j.add('truth', 40, 't40')
    assert stamps(out) == [(20, False)] and j.waiting           # 40 waits now
    assert out[0].parts['setpoint'] == 's0'        # the newest one
    assert stamps(j.add('setpoint', 40, 's40')) == [(40, True)] and not j.waiting
    assert j.counts['incomplete'] == 1 and j.counts['released'] == 2


def test_repeats_and_old_stamps():
    j = StampJoin(['truth', 'setpoint'], needed=['setpoint'])
    j.add('truth', 0, 't0')
    j.add('setpoint', 0, 's0')
    assert j.add('truth', 0, 't0') is None           # the plant re-offering set 0
    assert j.add('setpoint', 0, 's0') == []
    j.add('truth', 20, 't20')
    j.add('setpoint', 20, 's20')
    assert j.add('truth', 0, 't0') == []             # older than the last released: dropped
    assert j.counts == {'released': 2, 'incomplete': 0, 'repeated': 1, 'dropped_old': 1}


def test_depth_bounds_what_is_held_and_names_are_checked():
    j = StampJoin(['truth', 'setpoint'], needed=['setpoint'], depth=3)
    for k in range(10):
        j.add('setpoint', 1000 + k, k)
    assert len(j._held['setpoint']) == 3
    with pytest.raises(KeyError):
        j.add('attitude', 0, None)
    with pytest.raises(ValueError):
        StampJoin(['truth'], needed=['setpoint'])
