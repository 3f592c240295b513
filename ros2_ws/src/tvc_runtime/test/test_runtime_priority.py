"""The niceness a node process is asked for (TVC_NICE): unset means unchanged, anything but 0-19 is refused."""

import pytest

from tvc_runtime.priority import NICE_ENV, NICE_MAX, niceness


@pytest.mark.parametrize('text, value', [(None, 0), ('', 0), (' ', 0), ('0', 0), ('10', 10), (' 5 ', 5),
                                         (str(NICE_MAX), NICE_MAX)])
def test_valid_niceness(text, value):
    assert niceness({} if text is None else {NICE_ENV: text}) == value


@pytest.mark.parametrize('text', ['-1', '20', '2.5', 'low', '0x3'])
def test_invalid_niceness_names_the_variable_and_the_range(text):
    with pytest.raises(ValueError, match=rf"{NICE_ENV}='{text}': expected an integer 0 to 19"):
        niceness({NICE_ENV: text})
