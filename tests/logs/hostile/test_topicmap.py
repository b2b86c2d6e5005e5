"""Hostile topic maps (issue 12, D12's topic-map parts): values of the wrong type, a 5000-deep array.

Each is a ``TopicMapError`` of one line naming the file and the key, through
``parse_map`` / ``load_map`` and through ``uuvlab inspect --topic-map``
(bounded child: one line on stderr, exit 2, no traceback).
"""

from __future__ import annotations

import pytest

from tests.logs.hostile.bounded import REPO, cli_bounded
from uuvlab.logs.errors import TopicMapError
from uuvlab.logs.guess import guess_map
from uuvlab.logs.topicmap import load_map, parse_map

LOG = REPO / "datasets" / "paper" / "case-1.bag"
HEADING = '[heading]\ntopic = "/compass/heading"\nfield = "heading_deg"\n'
RANGE = '[[ranges]]\ntopic = "/sonar/bow_right"\nfield = "range"\nprobe = "bow_right"\n'

BAD = {
    "topic-int": ("[heading]\ntopic = 5\n", "[heading] topic must be a string, not the integer 5"),
    "field-bool": ('[heading]\ntopic = "/h"\nfield = true\n', "[heading] field must be a string"),
    "convert-array": (HEADING + "convert = [1]\n", "[heading] convert must be a string, not the array"),
    "stamp-date": (HEADING + "stamp = 2024-01-01\n", "[heading] stamp must be a string"),
    "probes-int": ('[[ranges]]\ntopic = "/s"\nprobes = 5\n', "[ranges] probes must be an array of strings"),
    "probes-nested": ('[[ranges]]\ntopic = "/s"\nprobes = [["a"]]\n', "[ranges] probes must be an array of strings"),
    "min-text": (RANGE + 'min_range_m = "abc"\n', "[ranges] min_range_m must be a finite number"),
    "max-nan": (RANGE + "max_range_m = nan\n", "[ranges] max_range_m must be a finite number, not the float nan"),
    "max-inf": (RANGE + "max_range_m = inf\n", "max_range_m must be a finite number"),
    "min-bool": (RANGE + "min_range_m = true\n", "min_range_m must be a finite number, not the boolean"),
    "table-int": ("heading = 5\n", "[heading] needs topic"),
    "ranges-ints": ("ranges = [1, 2]\n", "[ranges] needs topic"),
    "deep-array": (HEADING + "convert = " + "[" * 5000 + "]" * 5000 + "\n", "key 'convert' (line 4)"),
    "deep-inline": (
        '# a [ comment\nname = "[[["\n' + HEADING + "stamp = {a = " + "[" * 5000 + "]" * 5000 + "}\n",
        "key 'stamp' (line 6)",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_wrong_values_are_topic_map_errors_naming_file_and_key(tmp_path, case):
    text, needle = BAD[case]
    p = tmp_path / "map.toml"
    p.write_text(text)
    with pytest.raises(TopicMapError) as exc:
        load_map(p)
    msg = str(exc.value)
    assert needle in msg and str(p) in msg and "\n" not in msg and len(msg) < 300


def test_a_map_of_the_right_types_still_parses():
    m = parse_map(HEADING + RANGE + "min_range_m = 0\nmax_range_m = 10.5\n")
    (r,) = m.for_signal("ranges")
    assert (r.min_range_m, r.max_range_m) == (0.0, 10.5) and isinstance(r.min_range_m, float)


@pytest.mark.parametrize("case", ["topic-int", "deep-array", "max-nan"])
def test_inspect_with_a_bad_topic_map_is_one_line_exit_2(tmp_path, case):
    p = tmp_path / "map.toml"
    p.write_text(BAD[case][0])
    done = cli_bounded(["inspect", str(LOG), "--topic-map", str(p), "--no-cache"], timeout_s=120)
    assert done.returncode == 2, (done.returncode, done.stderr[-1500:])
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and BAD[case][1] in lines[0] and "Traceback" not in done.stderr


def test_guess_map_skips_topics_without_name_or_type():
    m = guess_map({None: "uuv_msgs/msg/Heading", "/compass/heading": None, "/c": "uuv_msgs/msg/Heading"})  # type: ignore[dict-item]  # a damaged log's None name/type is the case tested
    assert "heading" in [s.signal for s in m.sources] or "heading" in m.missing
