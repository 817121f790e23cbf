"""Config: defaults, presets, CLI precedence, validation messages, round trip, hash."""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import HEAVY

from llftc_bench.config import (
    CONFIG_DIR,
    Config,
    ConfigError,
    build_parser,
    config_hash,
    load_preset,
    order_id,
    parse_cli,
    validate,
)

SMOKE = str(CONFIG_DIR / "smoke.yaml")
PAPER = str(CONFIG_DIR / "paper.yaml")
DEFAULT = str(CONFIG_DIR / "default.yaml")


def write(tmp_path: Path, text: str, name: str = "preset.yaml") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def problems_of(excinfo: pytest.ExceptionInfo[ConfigError]) -> list[str]:
    return excinfo.value.problems


def only(problems: list[str], field: str) -> str:
    """The one problem about ``field`` (its message starts with the dotted name)."""
    hits = [p for p in problems if p.startswith(field + " ") or p.startswith(field + "[") or p.startswith(field + ":")]
    assert len(hits) == 1, (field, problems)
    return hits[0]


# ----------------------------------------------------------------------------- defaults


def test_defaults_are_the_documented_values():
    c = Config()
    assert (c.method, c.protocol, c.epochs, c.seed, c.output, c.run_name, c.wandb) == \
        ("gem", "cyclic", 10, 0, "runs", None, "offline")
    assert c.scenes == ("kitchen", "kitchen_island", "dining", "living", "studio")
    assert c.tasks == ("pickup_apple",) * 5
    assert (c.checkpoint_every, c.video, c.resume, c.overwrite) == (1, False, None, False)
    assert dataclasses.astuple(c.env) == ("teleport", "magic", 200, 0.25, 90.0, 30.0, 1.5, 1.0, "jitter")
    assert dataclasses.astuple(c.policy) == ("rrt", "default", (100, 100), 0.001, "adam", 20, None, 1e6)
    assert c.buffer.capacity == 300
    assert (c.gem.memory_strength, c.gem.eps) == (0.5, 1e-3)
    assert (c.ewc.lambda_, c.ewc.gamma) == (100.0, 1.0)
    assert c.agem.sample_size == 256
    assert (c.eval.test_episodes, c.eval.seed_offset, c.eval.every_cycle) == (1, 100000, False)
    validate(c)


def test_every_field_has_a_one_line_help():
    for cls in (Config, *(type(getattr(Config(), s)) for s in ("env", "policy", "buffer", "gem", "ewc", "agem", "eval"))):
        for f in dataclasses.fields(cls):
            text = f.metadata.get("help")
            assert text and "\n" not in text, (cls.__name__, f.name)


def test_configs_are_frozen():
    c = Config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.epochs = 3  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.policy.lr = 0.1  # type: ignore[misc]


def test_import_is_light():
    code = ("import sys, llftc_bench.config; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'torch', 'sapien', 'mani_skill', 'torchrl'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# ----------------------------------------------------------------------------- presets


def test_partial_preset_keeps_defaults(tmp_path):
    c = load_preset(write(tmp_path, "epochs: 4\npolicy:\n  lr: 0.01\n"))
    assert c.epochs == 4 and c.policy.lr == 0.01
    assert c.policy.hidden == (100, 100) and c.policy.optimizer == "adam" and c.method == "gem"
    assert c == dataclasses.replace(Config(), epochs=4, policy=dataclasses.replace(Config().policy, lr=0.01))
    assert c.sources["epochs"].endswith("preset.yaml") and "method" not in c.sources


def test_empty_preset_is_the_defaults(tmp_path):
    assert load_preset(write(tmp_path, "# nothing\n")) == Config()


def test_unknown_yaml_key_names_the_key_and_the_file(tmp_path):
    path = write(tmp_path, "epochs: 2\npolicy:\n  lrr: 0.01\nbogus: 1\n")
    with pytest.raises(ConfigError) as e:
        load_preset(path)
    msg = str(e.value)
    assert "policy.lrr: unknown key" in msg and "'lr'" in msg  # did-you-mean
    assert "bogus: unknown key" in msg
    assert msg.count(path) == 2 and len(problems_of(e)) == 2


def test_misplaced_key_suggests_its_section(tmp_path):
    with pytest.raises(ConfigError, match=r"lr: unknown key .*did you mean 'policy.lr'"):
        load_preset(write(tmp_path, "lr: 0.01\n"))


def test_wrong_yaml_types_are_reported_with_the_file(tmp_path):
    path = write(tmp_path, "epochs: three\nscenes: kitchen\nenv: teleport\nvideo: 1\n")
    with pytest.raises(ConfigError) as e:
        load_preset(path)
    p = problems_of(e)
    assert len(p) == 4
    assert only(p, "epochs") == f"epochs = 'three' (from {path}): expected an integer"
    assert "expected a list of strings" in only(p, "scenes")
    assert "expected a mapping of env.* fields" in only(p, "env")
    assert "expected true or false" in only(p, "video")


def test_missing_and_invalid_yaml_files(tmp_path):
    with pytest.raises(ConfigError, match=r"no such file; shipped presets: .*configs/paper.yaml"):
        load_preset(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_preset(write(tmp_path, "epochs: [1\n"))


def test_ewc_lambda_is_lambda_in_yaml(tmp_path):
    assert load_preset(write(tmp_path, "ewc:\n  lambda: 7\n")).ewc.lambda_ == 7.0
    assert load_preset(write(tmp_path, "ewc:\n  lambda_: 8\n")).ewc.lambda_ == 8.0


def test_shipped_presets():
    paper = load_preset(PAPER)
    validate(paper)
    # Table 1 (paper section 4.1)
    assert paper.policy.features == "paper" and paper.policy.hidden == (100, 100) and paper.policy.lr == 0.001
    assert paper.buffer.capacity == 300 and paper.gem.memory_strength == 0.5 and len(paper.scenes) == 5
    assert paper.epochs == 10 and paper.policy.optimizer == "sgd" and paper.policy.initial == "rrt"
    assert paper.env.max_actions == 200 and paper.method == "gem"
    smoke = load_preset(SMOKE)
    validate(smoke)
    assert smoke.scenes == ("kitchen", "living") and smoke.epochs == 1 and smoke.env.max_actions == 30
    assert (smoke.eval.test_episodes, smoke.policy.steps, smoke.wandb) == (1, 2, "disabled")
    default = load_preset(DEFAULT)
    validate(default)
    assert default.epochs == 10 and default.eval.test_episodes == 12  # per-cell Wilson half-width <= 0.25


# ----------------------------------------------------------------------------- CLI


@pytest.mark.parametrize("suite", ["paper", "paper_learns", "rooms", "goals", "long", "budget"])
def test_joint_gets_the_unbounded_buffer_in_every_suite_and_the_others_the_suites(suite):
    joint = parse_cli(["--suite", suite, "--method", "joint"])
    assert joint.buffer.capacity is None
    assert joint.sources["buffer.capacity"] == "method joint (unbounded by definition)"
    er = parse_cli(["--suite", suite, "--method", "er"])
    assert er.buffer == load_preset(CONFIG_DIR / "suites" / f"{suite}.yaml").buffer
    assert er.buffer.capacity in (300, 2000)
    assert dataclasses.replace(joint, method="er", buffer=er.buffer) == er   # nothing else differs


def test_joint_with_a_bounded_buffer_is_refused_naming_the_field():
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--method", "joint", "--buffer.capacity", "300"])
    assert only(problems_of(e), "buffer.capacity") == (
        "buffer.capacity = 300 (from flag --buffer.capacity): method joint trains on every pair of every task seen so "
        "far, so its buffer is unbounded: expected null; drop the flag (a preset's capacity does not apply to it)")
    with pytest.raises(ConfigError) as e:
        validate(dataclasses.replace(load_preset(SMOKE), method="joint"))   # a Config built in Python
    assert "method joint trains on every pair" in only(problems_of(e), "buffer.capacity")
    assert parse_cli(["--config", SMOKE, "--method", "joint", "--buffer.capacity", "null"]).buffer.capacity is None
    assert parse_cli(["--config", SMOKE, "--method", "er", "--buffer.capacity", "null"]).buffer.capacity is None


@pytest.mark.parametrize("value", ["0", "-1", "inf", "nan"])
def test_a_non_positive_or_non_finite_loss_bound_is_refused_naming_the_field(value):
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--policy.max-loss", value])
    assert only(problems_of(e), "policy.max_loss") == (
        f"policy.max_loss = {float(value)!r} (from flag --policy.max-loss): expected a positive finite loss bound, "
        "e.g. 1e6 (the default); a larger one only lets a diverging run go on longer")


def test_the_loss_bound_at_its_default_leaves_the_config_hash_alone():
    c = parse_cli(["--suite", "paper_learns", "--method", "gem"])
    assert c.policy.max_loss == 1e6
    # the hash of the committed run leaderboards/paper_learns/runs/gem-cyclic-s0-5d4a2e199bf1-o3a48, made before the bound
    assert config_hash(c) == "5d4a2e199bf1"
    assert config_hash(parse_cli(["--suite", "paper_learns", "--method", "gem", "--policy.max-loss", "1e3"])) != \
        "5d4a2e199bf1"


def test_the_derpp_gdumb_lwf_sections_leave_earlier_hashes_alone_and_are_recorded():
    """Every config carries them; at their defaults they are out of the hash (the committed run above
    keeps its hash), set they are in it; a budget derpp run records alpha and beta in config.derpp."""
    c = parse_cli(["--suite", "paper_learns", "--method", "gem"])
    assert config_hash(c) == "5d4a2e199bf1"
    assert (c.derpp.alpha, c.derpp.beta, c.derpp.memory_batch, c.gdumb.steps, c.lwf.lambda_, c.lwf.temperature) == \
        (0.1, 0.5, None, 500, 1.0, 2.0)
    for flag, value in (("--derpp.alpha", "0.2"), ("--gdumb.steps", "100"), ("--lwf.temperature", "3")):
        assert config_hash(parse_cli(["--suite", "paper_learns", "--method", "gem", flag, value])) != "5d4a2e199bf1"
    d = parse_cli(["--suite", "budget", "--method", "derpp", "--epochs", "1", "--derpp.alpha", "0.3"]).to_dict()
    assert d["derpp"] == {"alpha": 0.3, "beta": 0.5, "memory_batch": None}
    assert d["lwf"] == {"lambda": 1.0, "temperature": 2.0} and d["gdumb"] == {"steps": 500}


def test_no_flags_is_the_default_preset():
    assert parse_cli([]) == load_preset(DEFAULT)


def test_flags_override_the_preset():
    c = parse_cli(["--config", SMOKE, "--epochs", "2", "--seed", "1", "--method", "ewc", "--protocol", "sequential",
                   "--output", "out", "--run-name", "x", "--wandb", "disabled", "--checkpoint-every", "5",
                   "--video", "--overwrite"])
    assert (c.epochs, c.seed, c.method, c.protocol, c.output, c.run_name, c.wandb, c.checkpoint_every,
            c.video, c.overwrite) == (2, 1, "ewc", "sequential", "out", "x", "disabled", 5, True, True)
    assert c.env.max_actions == 30 and c.scenes == ("kitchen", "living")  # from the preset
    assert c.sources["epochs"] == "flag --epochs" and c.sources["env.max_actions"] == SMOKE


def test_scenes_and_tasks_flags():
    c = parse_cli(["--config", SMOKE, "--scenes", "kitchen,dining", "--tasks", "pickup_apple, open_fridge"])
    assert c.scenes == ("kitchen", "dining") and c.tasks == ("pickup_apple", "open_fridge")


def test_dotted_flags():
    c = parse_cli(["--config", SMOKE, "--env.navigation", "physical", "--policy.lr", "0.01", "--ewc.lambda", "10",
                   "--agem.sample-size", "64", "--buffer.capacity", "100", "--eval.test-episodes", "2",
                   "--policy.hidden", "64,32", "--policy.batch-size", "16", "--eval.every-cycle"])
    assert c.env.navigation == "physical" and c.policy.lr == 0.01 and c.agem.sample_size == 64
    assert c.buffer.capacity == 100 and c.eval.test_episodes == 2 and c.eval.every_cycle is True
    assert c.policy.hidden == (64, 32) and c.policy.batch_size == 16
    assert c.ewc.lambda_ == 10.0 and isinstance(c.ewc.lambda_, float)
    assert parse_cli(["--config", SMOKE, "--policy.batch-size", "none"]).policy.batch_size is None


def test_boolean_flags_can_turn_a_preset_value_off(tmp_path):
    path = write(tmp_path, (CONFIG_DIR / "smoke.yaml").read_text() + "video: true\n")
    assert load_preset(path).video is True
    assert parse_cli(["--config", path, "--no-video"]).video is False


def test_resume_flag(tmp_path):
    run = tmp_path / "runs" / "x"
    run.mkdir(parents=True)
    assert parse_cli(["--config", SMOKE, "--resume", str(run)]).resume == str(run)


def test_unknown_flag_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as e:
        parse_cli(["--policy.lrr", "0.1"])
    assert e.value.code == 2 and "unrecognized arguments: --policy.lrr" in capsys.readouterr().err


def test_help_lists_method_choices_and_field_help(capsys):
    from llftc_bench.protocol.plan import method_names

    text = build_parser().format_help()
    assert "{" + ",".join(method_names()) + "}" in text
    assert "--ewc.lambda" in text and "--agem.sample-size" in text and "--no-video" in text
    assert "paper: 300" in text  # a field's one-line docstring


def test_unknown_method_lists_the_choices():
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--method", "gemm"])
    from llftc_bench.protocol.plan import method_names

    assert only(problems_of(e), "method") == (
        f"method = 'gemm' (from flag --method): expected one of {method_names()} or module.path:ClassName (a Method "
        "subclass of your own); did you mean 'gem'?")


def test_unparsable_flag_values_are_reported_with_the_rest():
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--epochs", "two", "--policy.lr", "fast", "--buffer.capacity", "-1"])
    p = problems_of(e)
    assert only(p, "epochs") == "epochs = 'two' (from flag --epochs): expected an integer"
    assert only(p, "policy.lr") == "policy.lr = 'fast' (from flag --policy.lr): expected a number"
    assert "buffer.capacity = -1 (from flag --buffer.capacity): expected a finite number >= 1" in only(p, "buffer.capacity")
    assert len(p) == 3


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize("flags, field, value, allowed", [
    (["--buffer.capacity", "-5"], "buffer.capacity", "-5", ">= 1"),
    (["--gem.memory-strength", "-0.1"], "gem.memory_strength", "-0.1", "[0, inf)"),
    (["--gem.memory-strength", "inf"], "gem.memory_strength", "inf", "[0, inf)"),
    (["--epochs", "0"], "epochs", "0", ">= 1"),
    (["--policy.lr", "0"], "policy.lr", "0.0", "positive"),
    (["--policy.lr", "-0.01"], "policy.lr", "-0.01", "positive"),
    (["--env.max-actions", "0"], "env.max_actions", "0", ">= 1"),
    (["--policy.features", "pixels"], "policy.features", "'pixels'", "['paper', 'default', 'gaze', 'egocentric', 'egocentric_seen', 'goal']"),
    (["--policy.initial", "astar"], "policy.initial", "'astar'", "['rrt', 'random', 'rrt_paper', 'rrt_focused']"),
    (["--env.navigation", "fly"], "env.navigation", "'fly'", "['physical', 'teleport']"),
    (["--env.grasp", "glue"], "env.grasp", "'glue'", "['magic', 'physical']"),
    (["--policy.optimizer", "rmsprop"], "policy.optimizer", "'rmsprop'", "['sgd', 'adam']"),
    (["--protocol", "random"], "protocol", "'random'", "['cyclic', 'sequential']"),
    (["--wandb", "cloud"], "wandb", "'cloud'", "['offline', 'online', 'disabled']"),
    (["--ewc.gamma", "1.5"], "ewc.gamma", "1.5", "[0, 1]"),
    (["--derpp.alpha", "-1"], "derpp.alpha", "-1.0", "[0, inf)"),
    (["--derpp.beta", "-0.5"], "derpp.beta", "-0.5", "[0, inf)"),
    (["--derpp.alpha", "nan"], "derpp.alpha", "nan", "[0, inf)"),
    (["--derpp.beta", "inf"], "derpp.beta", "inf", "[0, inf)"),
    (["--derpp.memory-batch", "0"], "derpp.memory_batch", "0", ">= 1"),
    (["--lwf.lambda", "-1"], "lwf.lambda", "-1.0", "[0, inf)"),
    (["--lwf.temperature", "0"], "lwf.temperature", "0.0", "(0, inf)"),
    (["--lwf.temperature", "inf"], "lwf.temperature", "inf", "(0, inf)"),
    (["--gdumb.steps", "0"], "gdumb.steps", "0", ">= 1"),
    (["--policy.hidden", "100,0"], "policy.hidden", "[100, 0]", ">= 1"),
    (["--eval.test-episodes", "0"], "eval.test_episodes", "0", ">= 1"),
    (["--run-name", "a/b"], "run_name", "'a/b'", "without '/'"),
])
def test_each_bad_value_names_field_value_allowed_and_flag(flags, field, value, allowed):
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, *flags])
    msg = only(problems_of(e), field)
    assert msg.startswith(f"{field} = {value} (from flag {flags[0]}): ")
    assert allowed in msg


def test_unknown_scene_lists_the_shipped_ones():
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--scenes", "kitchen,garage"])
    assert only(problems_of(e), "scenes") == (
        "scenes[1] = 'garage' (from flag --scenes): unknown scene; shipped scenes: "
        "['dining', 'kitchen', 'kitchen_island', 'living', 'studio'], or the path of a scene .yaml file")


def test_tasks_must_match_scenes_in_number():
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--scenes", "kitchen,dining,studio"])
    msg = only(problems_of(e), "tasks")
    assert msg.startswith(f"tasks = ['pickup_apple', 'pickup_apple'] (from {SMOKE}): expected one goal task per scene")
    assert "2 task(s) for 3 scene(s)" in msg and "flag --scenes" in msg


def test_unknown_task_file():
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--tasks", "pickup_apple,pickup_banana"])
    msg = only(problems_of(e), "tasks")
    assert msg.startswith("tasks[1] = 'pickup_banana' (from flag --tasks): unknown goal task; shipped tasks: [")
    assert "'open_fridge'" in msg and "'pickup_apple'" in msg


def test_goal_object_the_scene_lacks(tmp_path):
    task = tmp_path / "pickup_banana.json"
    task.write_text(json.dumps({"object": "banana", "status": "PickUp"}))
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--tasks", f"pickup_apple,{task}"])
    msg = only(problems_of(e), "tasks")
    assert msg.startswith(f"tasks[1] = '{task}' (from flag --tasks): does not fit scene 'living' (scenes[1]): ")
    assert "has no object 'banana'" in msg and "'apple'" in msg  # what the scene has


def test_receptacle_the_scene_lacks():
    # fridge_apple_to_table puts the apple on the dining room's table: the kitchen has none
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--scenes", "dining,kitchen", "--tasks", "fridge_apple_to_table,fridge_apple_to_table"])
    msg = only(problems_of(e), "tasks")
    assert msg.startswith("tasks[1] = 'fridge_apple_to_table' (from flag --tasks): does not fit scene 'kitchen'")
    assert "no receptacle 'dining_table'" in msg


def test_resume_must_exist_and_excludes_overwrite(tmp_path):
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--resume", str(tmp_path / "missing"), "--overwrite"])
    p = problems_of(e)
    assert "expected an existing run directory" in only(p, "resume")
    assert "cannot be true together with resume" in only(p, "overwrite")


def test_all_problems_are_reported_at_once(tmp_path):
    path = write(tmp_path, "epochs: 0\nbuffer:\n  capacity: -1\n")
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", path, "--gem.memory-strength", "-1", "--scenes", "kitchen,attic", "--tasks", "nope",
                   "--policy.features", "pixels", "--policy.lr", "-1", "--env.max-actions", "0"])
    p = problems_of(e)
    fields = sorted(m.split(" ")[0] for m in p)
    assert fields == sorted(["epochs", "buffer.capacity", "gem.memory_strength", "scenes[1]", "tasks", "tasks[0]",
                             "policy.features", "policy.lr", "env.max_actions"])
    assert only(p, "epochs").startswith(f"epochs = 0 (from {path}): ")
    assert only(p, "buffer.capacity").startswith(f"buffer.capacity = -1 (from {path}): ")
    assert str(e.value).startswith("9 config problems:\n  - ")


def test_validate_reports_wrong_python_types():
    with pytest.raises(ConfigError) as e:
        validate(dataclasses.replace(Config(), epochs="3"))  # type: ignore[arg-type]
    assert problems_of(e) == ["epochs = '3' (from default): expected an integer"]


def test_source_defaults_to_default_for_python_built_configs():
    with pytest.raises(ConfigError) as e:
        validate(dataclasses.replace(Config(), epochs=0))
    assert only(problems_of(e), "epochs").startswith("epochs = 0 (from default): ")


# ----------------------------------------------------------------------------- dict and hash


def test_to_dict_from_dict_round_trip():
    c = parse_cli(["--config", SMOKE, "--ewc.lambda", "3", "--policy.hidden", "8,4", "--seed", "5", "--run-name", "r"])
    d = c.to_dict()
    assert json.loads(json.dumps(d)) == d  # JSON-ready
    assert d["ewc"] == {"lambda": 3.0, "gamma": 1.0} and d["policy"]["hidden"] == [8, 4]
    assert d["scenes"] == ["kitchen", "living"] and d["run_name"] == "r" and "sources" not in d
    back = Config.from_dict(json.loads(json.dumps(d)))
    assert back == c and back.to_dict() == d
    assert Config.from_dict(Config().to_dict()) == Config()


def test_hash_ignores_run_only_fields():
    base = Config()
    h = config_hash(base)
    assert len(h) == 12 and int(h, 16) >= 0
    for change in (dict(seed=7), dict(output="elsewhere"), dict(run_name="x"), dict(wandb="disabled"),
                   dict(checkpoint_every=9), dict(video=True), dict(resume="runs/x"), dict(overwrite=True)):
        assert config_hash(dataclasses.replace(base, **change)) == h, change


def test_hash_changes_with_what_changes_results():
    base = Config()
    h = config_hash(base)
    assert config_hash(dataclasses.replace(base, method="ewc")) != h
    assert config_hash(dataclasses.replace(base, policy=dataclasses.replace(base.policy, lr=0.01))) != h
    assert config_hash(dataclasses.replace(base, eval=dataclasses.replace(base.eval, test_episodes=2))) != h
    assert config_hash(dataclasses.replace(base, scenes=("kitchen",) * 5)) != h
    # another order of the same tasks: one config (averaged over orders), told apart by order_id
    reordered = dataclasses.replace(base, scenes=base.scenes[::-1])
    assert config_hash(reordered) == h and order_id(reordered) != order_id(base)


def test_hash_is_stable_across_sources(tmp_path):
    # the same values from YAML, from flags and from Python hash alike (ints become floats)
    from_yaml = load_preset(write(tmp_path, "policy:\n  lr: 1\nseed: 3\n"))
    from_cli = parse_cli(["--config", DEFAULT, "--policy.lr", "1.0"])
    from_py = dataclasses.replace(Config(), policy=dataclasses.replace(Config().policy, lr=1.0))
    assert config_hash(from_yaml) == config_hash(from_py)
    assert config_hash(from_cli) == config_hash(dataclasses.replace(load_preset(DEFAULT), policy=from_py.policy))
    # pinned: a change to the hash's recipe splits the leaderboard's averages, so it must be deliberate
    assert config_hash(Config()) == "2026e3ee9c69"  # buffer.per_task joined the config (before: a468d326f174, ee8b8da00bc7)


#: what a refusal must not import: seconds each, and nothing of them is needed to check names
def test_a_refused_run_imports_no_torch_sapien_or_maniskill():
    """The real CLI refuses bad values (one per registry) before the classes they name are
    imported; the same check of a valid preset imports none of them either."""
    code = (
        "import sys\n"
        "from llftc_bench.cli.run import main\n"
        f"rc = main(['--config', {SMOKE!r}, '--wandb', 'disabled', '--method', 'gemm', '--env.grasp', 'glue', "
        "'--env.navigation', 'fly', '--policy.initial', 'rt', '--policy.features', 'xyz', "
        "'--buffer.selection', 'bb', '--eval.start', 'grid', '--epochs', '0'])\n"
        "from llftc_bench.config import parse_cli\n"
        f"parse_cli(['--config', {str(CONFIG_DIR / 'suites' / 'goals.yaml')!r}])\n"
        f"print(rc, sorted(m for m in {HEAVY!r} if m in sys.modules))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout.split("\n")[0] == "2 []", proc.stdout + proc.stderr
    for fragment in ("method = 'gemm'", "env.grasp = 'glue'", "env.navigation = 'fly'", "policy.initial = 'rt'",
                     "policy.features = 'xyz'", "buffer.selection = 'bb'", "eval.start = 'grid'", "epochs = 0"):
        assert fragment in proc.stderr, (fragment, proc.stderr)


def test_a_balanced_selection_below_one_entry_per_task_is_refused():
    """The one check that reads a selection rule's class (its quotas)."""
    with pytest.raises(ConfigError) as e:
        parse_cli(["--config", SMOKE, "--buffer.selection", "b_balanced", "--buffer.capacity", "1"])
    assert "splits the capacity into equal quotas" in only(problems_of(e), "buffer.capacity")
    parse_cli(["--config", SMOKE, "--buffer.selection", "b", "--buffer.capacity", "1"])
