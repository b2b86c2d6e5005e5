"""metadata.yaml read through libyaml's events when it is in the plain subset, else by ruamel (issue 15).

Whatever the text, the fast reader either declines (ruamel reads it, as
before) or gives exactly what ruamel's safe loader gives: checked on every
real bag's metadata in the repository and on random documents, both made of
the subset's values and random strings of its characters.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ruamel.yaml import YAML

from uuvlab.logs.readers import metadata
from uuvlab.logs.readers.metadata import _plain_subset, _Unsure

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(metadata._CLOADER is None, reason="PyYAML without libyaml: ruamel reads every file")


def ruamel(text: str) -> tuple[str, Any]:
    """("ok", document) or ("error", None) as the pure-Python reader of ``metadata._parse`` gives it."""
    yaml = YAML(typ="safe", pure=True)
    yaml.Composer = metadata._LimitedComposer
    try:
        return "ok", yaml.load(text)
    except Exception:  # noqa: BLE001 - any refusal: the fast reader must then decline too
        return "error", None


def assert_declines_or_agrees(text: str) -> bool:
    """True when the fast reader took the text (and agreed with ruamel)."""
    try:
        fast = _plain_subset(text)
    except _Unsure:
        return False
    outcome, want = ruamel(text)
    assert outcome == "ok", text
    assert fast == want and repr(fast) == repr(want), text  # repr: True is not 1, 1 is not 1.0
    return True


def test_every_bag_metadata_in_the_repository_is_read_alike() -> None:
    files = sorted(REPO.glob("datasets/**/metadata.yaml"))
    assert files
    taken = [assert_declines_or_agrees(f.read_text()) for f in files]
    assert all(taken)  # what rosbag2 and uuvlab's writer write is in the subset: the fast path is the common one


WORDS = st.sampled_from(
    ["cdr", "/sonar/bow_right", "std_msgs/msg/String", "keep_last", "RIHS01_df66", "x.db3", "yes", "No", "ON", "y"]
    + ["True", "NULL", "null", "true", "false", "nan", "Inf", "a_b-c.d", "02-case2-right.mcap", "1-e5", "12-t1"]
)
SCALARS = st.one_of(
    WORDS,
    st.integers(-(2**70), 2**70),
    st.booleans(),
    st.none(),
    st.text(alphabet="ab :#'-/.,[]{}01", max_size=12),
)
DOCS = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.one_of(WORDS, st.integers(0, 9)), inner, max_size=4)
    ),
    max_leaves=25,
)


@settings(max_examples=300, deadline=None)
@given(DOCS, st.booleans())
def test_random_documents_are_read_alike(doc: Any, flow: bool) -> None:
    buf = io.StringIO()
    yaml = YAML(typ="safe", pure=True)
    yaml.default_flow_style = flow
    yaml.dump({"rosbag2_bagfile_information": doc}, buf)
    assert_declines_or_agrees(buf.getvalue())


@settings(max_examples=500, deadline=None)
@given(st.text(alphabet="abet01-_/.:' \n[]{},#", max_size=60))
def test_random_text_of_the_subset_characters_is_read_alike(text: str) -> None:
    assert_declines_or_agrees(text)


def test_what_ruamel_refuses_or_reads_otherwise_is_left_to_it() -> None:
    for text in (
        "a: 1\na: 2\n",  # a repeated key: ruamel refuses it, libyaml would keep the last
        "a: yes\n",  # a boolean in YAML 1.1, text in 1.2
        "a: 0o17\n",
        "a: 1e3\n",
        "a: 2001-12-14\n",
        "a: 1:20\n",
        "a: &x 1\nb: *x\n",
        "%YAML 1.1\n---\na: 1\n",
        'a: "q"\n',
        "a:\t1\n",
        "a: 1\n---\nb: 2\n",
        "[" * (metadata.MAX_DEPTH + 1) + "]" * (metadata.MAX_DEPTH + 1),
    ):
        assert not assert_declines_or_agrees(text), text
