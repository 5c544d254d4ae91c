"""The JSON payload convention of docs/design.md: schema tags, refusals that say why."""

import pytest

from bumpers_ros.payload import decode, encode, finite, PayloadError


def test_round_trip_keeps_schema_and_fields():
    text = encode('bumpers/route/1', goal_id='g1', segments=[{'type': '2F'}])
    doc = decode(text, 'bumpers/route/1', required=['goal_id', 'segments'])
    assert doc['goal_id'] == 'g1' and doc['segments'][0]['type'] == '2F'


@pytest.mark.parametrize('text, words', [
    ('{not json', 'not valid JSON'),
    ('[1, 2]', 'JSON object'),
    ('{"schema": "bumpers/plans/1"}', "expected 'bumpers/route/1'"),
    ('{"schema": "bumpers/route/1"}', 'missing field(s) goal_id'),
    ('{"schema": "bumpers/route/1", "goal_id": NaN}', 'NaN is not allowed'),
])
def test_malformed_payloads_are_refused_with_a_reason(text, words):
    with pytest.raises(PayloadError) as info:
        decode(text, 'bumpers/route/1', required=['goal_id'])
    assert words in str(info.value)


def test_encode_sends_non_finite_numbers_as_null():
    text = encode('bumpers/status/1', progress=float('nan'), eta=[1.0, float('inf')])
    assert 'NaN' not in text and 'Infinity' not in text
    doc = decode(text, 'bumpers/status/1')
    assert doc['progress'] is None and doc['eta'] == [1.0, None]


def test_finite_names_the_field():
    assert finite(2, 'x') == 2.0
    with pytest.raises(PayloadError, match='speed'):
        finite(float('inf'), 'speed')
    with pytest.raises(PayloadError, match='below 0'):
        finite(-1, 'duration', low=0)
