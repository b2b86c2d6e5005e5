"""Campaign planning: which logs a command line names, and what campaign.toml says about them."""

from __future__ import annotations

from pathlib import Path

import pytest

from uuvlab.campaign.plan import find_runs, plan_campaign, read_campaign_toml
from uuvlab.metrics import SettingsError, Thresholds, Window


def test_find_runs_and_plan(campaign_dir: Path):
    runs = find_runs([str(campaign_dir)])
    names = sorted(p.relative_to(campaign_dir).as_posix() for _, p in runs)
    # The rosbag2 folders are runs as a whole; the hidden folder is skipped.
    assert names == ["broken.bag", "calm/pool-calm", "case1.bag", "case2.mcap", "case3"]
    tasks = {t.run_key: t for t in plan_campaign([str(campaign_dir)])}
    assert set(tasks) == {"case1.bag", "case2.mcap", "broken.bag", "calm/pool-calm", "case3"}
    t1 = tasks["case1.bag"]
    assert t1.campaign == "pool-week" and t1.case == "I" and t1.expected == "pass" and t1.target_deg == 15.0
    assert tasks["case2.mcap"].case == "II" and tasks["case3"].case is None
    assert len(plan_campaign([str(campaign_dir / "case*")])) == 3
    # A recursive glob; the mcap file inside the case3 bag folder stands for the bag.
    deep = find_runs([str(campaign_dir / "**" / "*.mcap")])
    assert sorted(p.name for _, p in deep) == ["case2.mcap", "case3"]
    with pytest.raises(SettingsError, match="no such file"):
        find_runs([str(campaign_dir / "nothing-*.bag")])


def test_campaign_toml_window_and_thresholds_and_command_line_override(tmp_path: Path, campaign_dir: Path):
    folder = tmp_path / "w"
    (folder / "sub").mkdir(parents=True)
    (folder / "sub" / "a.bag").write_bytes((campaign_dir / "case1.bag").read_bytes())
    (folder / "campaign.toml").write_text(
        'name = "wk"\n[window]\nkind = "from"\nstart_s = 20.0\n'
        "[thresholds]\nmax_std_deviation_deg = 0.1\n"
        '[runs."sub/a.bag"]\ncase = "A1"\nexpected = "fail"\n'
    )
    (task,) = plan_campaign([str(folder)])
    # The toml in a parent folder applies; its run entry is relative to the toml's folder.
    assert task.campaign == "wk" and task.case == "A1" and task.expected == "fail" and task.run_key == "sub/a.bag"
    assert task.settings.window == Window.from_time(20.0)
    assert task.settings.thresholds == Thresholds(max_std_deviation_deg=0.1)
    (over,) = plan_campaign([str(folder)], "other", window=Window.whole())
    assert over.campaign == "other" and over.settings.window == Window.whole()
    assert over.config_hash != task.config_hash


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("nme = 'x'\n", "nme"),
        ("[window]\nkind = 'from'\n", "window.start_s"),
        ("[thresholds]\nmax_std = 3\n", "thresholds.max_std"),
        ("[runs.'a.bag']\nexpected = 'maybe'\n", "runs.a.bag.expected"),
        ("[runs.'a.bag']\nowner = 'me'\n", "runs.a.bag.owner"),
        ("runs = 3\n", "runs"),
        ("name = 3\n", "name"),
        ("name = \n", "cannot read"),
    ],
)
def test_bad_campaign_toml_names_the_file_and_the_key(tmp_path: Path, text: str, where: str) -> None:
    path = tmp_path / "campaign.toml"
    path.write_text(text)
    with pytest.raises(SettingsError) as err:
        read_campaign_toml(path)
    assert str(path) in str(err.value) and where in str(err.value)


def test_campaign_toml_read(tmp_path: Path) -> None:
    path = tmp_path / "campaign.toml"
    path.write_text('name = "wk"\n[window]\nkind = "whole"\n[runs."a.bag"]\ncase = "A1"\ntarget_deg = 90\n')
    toml = read_campaign_toml(path)
    assert (toml.folder, toml.name, toml.window, toml.thresholds) == (tmp_path, "wk", Window.whole(), None)
    assert toml.runs == {"a.bag": {"case": "A1", "target_deg": 90}}


def test_a_folder_without_logs_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("no logs here")
    with pytest.raises(SettingsError, match="no log files"):
        find_runs([str(tmp_path)])
