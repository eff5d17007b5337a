"""Page cursors of ``POST /v1/patterns`` (service.paging): opaque to clients, an offset to the engine."""
import pytest

from engine.errors import InvalidInput
from service.paging import decode_cursor, encode_cursor


@pytest.mark.parametrize("offset", [0, 7, 10**17])
def test_a_cursor_stands_for_its_offset(offset):
    assert decode_cursor(encode_cursor(offset)) == offset


def test_no_cursor_is_the_first_page_and_no_next_page_is_no_cursor():
    assert decode_cursor(None) == 0 and encode_cursor(None) is None


@pytest.mark.parametrize("cursor", ["nonsense", "cDE6LTE", "", encode_cursor(10**18)])  # p1:-1; 19 digits
def test_bad_cursor(cursor):
    with pytest.raises(InvalidInput) as err:
        decode_cursor(cursor)
    assert err.value.field == "cursor"
