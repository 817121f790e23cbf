"""A method of the user's own: ``--method module.path:ClassName`` from a module outside the
checkout, its config section declared beside it, refusals of what cannot be loaded, and the
config hash of every committed result file kept while the shipped sections moved.

The module is docs/methods.md's example (``mymethods.py``), written into a folder outside the
repository; the end-to-end test runs docs/methods.md's command and sweep file as shown."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import HEAVY, repo_env

from llftc_bench.config import Config, ConfigError, build_parser, config_hash, parse_cli
from llftc_bench.methods import METHODS, MethodLoadError, load_method

REPO = Path(__file__).resolve().parents[1]
METHODS_DOC = REPO / "docs" / "methods.md"
SMOKE = str(REPO / "configs" / "smoke.yaml")


def example(name: str) -> str:
    """The fenced block after ``<!-- example: name -->`` in docs/methods.md."""
    (block,) = re.findall(rf"<!-- example: {re.escape(name)} -->\n```[a-z]*\n(.*?)```", METHODS_DOC.read_text(), re.S)
    return block


@pytest.fixture
def mymethods(tmp_path, monkeypatch):
    """docs/methods.md's mymethods.py (plus a function and a bad section) in a folder on sys.path;
    the folder. Unloaded again after the test."""
    folder = tmp_path / "mods"
    folder.mkdir()
    (folder / "mymethods.py").write_text(example("mymethods.py") + BAD)
    monkeypatch.syspath_prepend(str(folder))
    yield folder
    for name in [m for m in METHODS if m.startswith("mymethods:")]:
        METHODS.pop(name)
    sys.modules.pop("mymethods", None)


#: appended to the example: what is refused when it loads
BAD = '''

def NotAMethod():
    return None


@dataclass(frozen=True)
class ListConfig:
    sizes: dict | None = setting(None, "a mapping: not a type a config can hold")


class Listed(LastTwo):
    config_section = "listed"
    config = ListConfig
'''


def test_a_method_section_of_its_own_is_keys_flags_help_and_hash(mymethods):
    cfg = parse_cli(["--config", SMOKE, "--method", "mymethods:LastTwo", "--last_two.window", "3"])
    assert cfg.last_two.window == 3 and cfg.sources["last_two.window"] == "flag --last-two.window"
    d = cfg.to_dict()
    assert d["method"] == "mymethods:LastTwo" and d["last_two"] == {"window": 3}
    assert list(d)[-2:] == ["last_two", "eval"]  # method sections before eval, the own one after the shipped
    assert Config.from_dict(d) == cfg  # a result file's config reads back
    window2 = parse_cli(["--config", SMOKE, "--method", "mymethods:LastTwo"])
    assert config_hash(window2) != config_hash(cfg)  # the section is part of the hash
    assert parse_cli(["--config", SMOKE, "--method", "mymethods:LastTwo", "--last-two.window", "2"]) == window2
    # a shipped method's config in the same process has no such section, and its pinned hash
    assert "last_two" not in parse_cli(["--config", SMOKE]).to_dict()
    assert config_hash(Config()) == "2026e3ee9c69"
    text = build_parser("mymethods:LastTwo").format_help()
    assert "--last-two.window WINDOW" in text and "tasks trained on together" in text
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--method", "mymethods:LastTwo", "--last_two.window", "two"])
    assert e.value.problems == ["last_two.window = 'two' (from flag --last-two.window): expected an integer"]
    with pytest.raises(SystemExit):  # a shipped method has no last_two flag
        parse_cli(["--config", SMOKE, "--method", "gem", "--last_two.window", "2"])


def test_a_preset_names_the_method_and_its_section(mymethods, tmp_path):
    preset = tmp_path / "mine.yaml"
    preset.write_text(Path(SMOKE).read_text() + "\nmethod: mymethods:LastTwo\nlast_two: {window: 4}\n")
    cfg = parse_cli(["--config", str(preset)])
    assert (cfg.method, cfg.last_two.window, cfg.sources["last_two.window"]) == ("mymethods:LastTwo", 4, str(preset))
    preset.write_text(Path(SMOKE).read_text() + "\nmethod: mymethods:LastTwo\nlast_two: {windw: 4}\n")
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", str(preset)])
    assert "last_two.windw: unknown key" in e.value.problems[0] and "did you mean 'window'?" in e.value.problems[0]


def test_a_field_of_an_unsupported_type_is_refused_when_the_method_loads(mymethods):
    with pytest.raises(MethodLoadError) as e:
        load_method("mymethods:Listed")
    assert str(e.value) == ("--method 'mymethods:Listed': mymethods.Listed.config = ListConfig: field 'sizes' has "
                            "type dict | None, which a config cannot hold; expected one of bool, int, float, str, "
                            "X | None, tuple[X, ...] (X one of bool, int, float, str)")
    assert "mymethods:Listed" not in METHODS


#: (--method, the one line of stderr after "error: ")
REFUSED = [
    ("nosuchmodule:X", "--method 'nosuchmodule:X': cannot import module 'nosuchmodule' (ModuleNotFoundError: No "
                       "module named 'nosuchmodule'); expected a module on the Python path"),
    ("mymethods:NotAMethod", "--method 'mymethods:NotAMethod': mymethods.NotAMethod is a function, not a subclass "
                             "of llftc_bench.methods.base.Method; expected a learning rule class"),
    ("mymethods:Missing", "--method 'mymethods:Missing': module 'mymethods' ({mods}/mymethods.py) has no attribute "
                          "'Missing'; the Method subclasses it holds: ['LastTwo', 'Listed']"),
    ("mymethods:Listed", "--method 'mymethods:Listed': mymethods.Listed.config = ListConfig: field 'sizes' has type"),
]


def test_what_cannot_be_loaded_is_refused_in_one_line_with_nothing_written(mymethods, tmp_path):
    """The real CLI, run from a folder outside the checkout with the module on PYTHONPATH: one
    line each, exit status 2, no run folder."""
    env = repo_env()
    env["PYTHONPATH"] += f":{mymethods}"
    procs = {spec: subprocess.Popen([sys.executable, "-m", "llftc_bench.run", "--config", SMOKE, "--method", spec,
                                     "--wandb", "disabled", "--output", str(tmp_path / spec.replace(":", "."))],
                                    cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for spec, _ in REFUSED}
    for spec, line in REFUSED:
        _, err = procs[spec].communicate(timeout=300)
        assert procs[spec].returncode == 2, err
        assert err.count("\n") == 1 and err.startswith("error: " + line.format(mods=mymethods)), err
        assert not (tmp_path / spec.replace(":", ".")).exists()


def test_a_shipped_method_is_refused_and_listed_without_torch():
    """Checking a shipped method's flags reads the shipped sections only: no torch."""
    code = ("import sys\nfrom llftc_bench.config import build_parser, parse_cli\n"
            f"parse_cli(['--config', {SMOKE!r}, '--method', 'ewc_online', '--ewc.gamma', '0.5'])\n"
            "text = build_parser('finetune').format_help()\n"
            f"print('--agem.sample-size' in text, sorted(m for m in {HEAVY!r} if m in sys.modules))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=repo_env())
    assert proc.stdout.strip() == "True []", proc.stdout + proc.stderr


def test_every_shipped_rule_declares_a_shipped_section_or_none():
    """A shipped rule's section is read without importing it (its registry path), so it must be
    one of SHIPPED_SECTIONS, the class's own ``config``."""
    from llftc_bench.methods.hyperparameters import SHIPPED_SECTIONS

    sections = {name: (METHODS[name].config_section, METHODS[name].config) for name in METHODS}
    assert all(cls is None and sec is None or SHIPPED_SECTIONS[sec] is cls for sec, cls in sections.values())
    assert sorted({sec for sec, _ in sections.values() if sec}) == sorted(SHIPPED_SECTIONS)


def test_every_committed_result_file_keeps_its_config_hash():
    """Every suite's committed run (leaderboards/<suite>/runs) reads back to its recorded hash. The
    default preset's runs (leaderboards/runs/) were made under an earlier recipe (commit ff9a5a1,
    before buffer.per_task joined the config), which their own folder names record."""
    files = sorted(p for p in (REPO / "leaderboards").glob("*/runs/*/results.json")
                   if p.parent.parent.parent != REPO / "leaderboards")
    assert len(files) >= 600
    wrong = []
    for f in files:
        d = json.loads(f.read_text())
        if config_hash(Config.from_dict(d["config"])) != d["config_hash"]:
            wrong.append(str(f.relative_to(REPO)))
    assert wrong == []


def test_a_sweeps_runs_get_the_modules_folder_on_their_pythonpath(mymethods):
    from llftc_bench.experiments.launchers import REPO as LAUNCH_REPO
    from llftc_bench.experiments.launchers import run_pythonpath

    load_method("mymethods:LastTwo")
    assert run_pythonpath(["gem", "mymethods:LastTwo"]).split(":") == [str(LAUNCH_REPO), str(mymethods.resolve())]
    assert run_pythonpath(["gem", "finetune"]) == str(LAUNCH_REPO)


@pytest.mark.slow
def test_docs_command_and_sweep_run_from_outside_the_checkout(mymethods, tmp_path, smoke_sweep):
    """docs/methods.md's command (one smoke run) and sweep file, from a folder outside the
    checkout with the module on PYTHONPATH. The sweep's finetune run is the smoke sweep's
    (conftest's ``smoke_sweep``: same preset, order, seed and flags) and its LastTwo window-2 run
    is the command's, so compare launches one run, window 3, in a subprocess."""
    work = tmp_path / "work"
    runs = work / "runs"
    work.mkdir()
    (finetune,) = smoke_sweep[0].glob("finetune-cyclic-s0-*-of238")  # of238: the order kitchen, living
    shutil.copytree(finetune, runs / finetune.name)
    env = repo_env()
    env["PYTHONPATH"] += f":{mymethods}"
    command = example("run a method of your own").split() + ["--output", str(runs)]
    p = subprocess.run([sys.executable, "-m", *command[2:]], cwd=work, env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    (own,) = runs.glob("mymethods.LastTwo-*/results.json")
    res = json.loads(own.read_text())
    assert (res["method"], res["config"]["last_two"], res["status"]) == ("mymethods:LastTwo", {"window": 2}, "finished")
    (work / "sweep.yaml").write_text(example("sweep.yaml"))
    p = subprocess.run([sys.executable, "-m", "llftc_bench.compare", "sweep.yaml", "--output", str(runs),
                        "--leaderboard-out", str(work / "lb"), "--workers", "1"], cwd=work, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "3 runs in" in p.stdout and "2 finished (skipped), 1 new" in p.stdout, p.stdout
    windows = sorted(json.loads(f.read_text())["config"]["last_two"]["window"]
                     for f in runs.glob("mymethods.LastTwo-*/results.json"))
    assert windows == [2, 3]
    board = (work / "lb" / "README.md").read_text()
    # two configs of one method: each row names its config hash and commit
    rows = [line for line in board.splitlines() if line.startswith("| mymethods:LastTwo (")]
    assert len(rows) == 2 and any(line.startswith("| finetune | cyclic |") for line in board.splitlines()), board
