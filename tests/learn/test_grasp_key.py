"""GraspKey: the one format of a simulated grasp's id, written by train and read by explain."""

from __future__ import annotations

import re
from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from grasplens.errors import LearnError
from grasplens.learn.pipeline import GraspKey, grasp_key

names = st.text(min_size=1, max_size=30)


@given(names, names, names, names, st.integers(0, 2**63 - 1))
def test_every_key_parses_back_to_the_names_it_was_made_from(obj, gripper, preshape, context, hid):
    key = GraspKey(obj, gripper, preshape, context, hid)
    text = key.format()
    assert len(text.split("/")) == 5
    assert GraspKey.parse(text) == key


def test_ordinary_names_are_written_as_they_are():
    row = SimpleNamespace(
        object="YcbMug", gripper="parallel_jaw", preshape="default", context="table:0",
        hypothesis_id=12,
    )  # fmt: skip
    assert grasp_key(row) == "YcbMug/parallel_jaw/default/table:0/12"
    assert str(GraspKey.from_row(row)) == "YcbMug/parallel_jaw/default/table:0/12"


def test_a_slash_inside_a_name_does_not_shift_the_other_names():
    # A context file's or a user gripper's name may hold '/' (a path); it is escaped, not split.
    key = GraspKey("box", "robotiq/2f85", "pinch", "bins/deep", 3)
    assert key.format() == "box/robotiq%2F2f85/pinch/bins%2Fdeep/3"
    assert GraspKey.parse(key.format()).context == "bins/deep"
    assert GraspKey.parse("a%25b/g/p/c/0").object == "a%b"


@pytest.mark.parametrize(
    "text",
    [
        "metrics.csv/3",  # a photo's id
        "box/parallel_jaw/default/free_float",  # no id
        "box/parallel_jaw/default/table/0/1",  # six parts
        "box/parallel_jaw/default/free_float/-1",
        "box/parallel_jaw/default/free_float/x1",
        "box/parallel_jaw/default/free_float/١",  # a non-ASCII digit
        "box/parallel_jaw/default/free_float/9223372036854775808",  # beyond int64
        "box//default/free_float/1",  # an empty name
    ],
)
def test_a_text_that_is_not_a_key_is_refused_with_the_expected_form(text):
    message = (
        f"grasp {text!r} is not a simulated grasp; expected object/gripper/preshape/context/id"
    )
    with pytest.raises(LearnError, match=re.escape(message)):
        GraspKey.parse(text)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("object", "", "grasp key object '' is not a name; expected a non-empty string"),
        ("context", 3, "grasp key context 3 is not a name; expected a non-empty string"),
        ("hypothesis_id", -1, "grasp key hypothesis_id -1 is invalid; expected an integer from 0"),
        ("hypothesis_id", True, "grasp key hypothesis_id True is invalid"),
        ("hypothesis_id", 2**63, "grasp key hypothesis_id 9223372036854775808 is invalid"),
    ],
)
def test_a_key_with_a_bad_field_names_the_field(field, value, message):
    fields = {"object": "box", "gripper": "g", "preshape": "p", "context": "c", "hypothesis_id": 0}
    with pytest.raises(LearnError, match=re.escape(message)):
        GraspKey(**{**fields, field: value})
