"""The package as a user gets it: a wheel built from this tree, installed into a scratch
folder (not editable) and used from outside the repository.

Also, in the tree: what ``import llftc_bench`` costs and registers (the placeholders of
:mod:`llftc_bench.sim.scene.registration` build the same env as ManiSkill's own registration), and
how :mod:`llftc_bench.resources` finds the shipped ``configs/``.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
import yaml

from llftc_bench import resources
from llftc_bench.sim.scene import ids

REPO = Path(__file__).resolve().parents[1]
#: what a wheel is built from (what git tracks there, less tests, benchmarks, baselines, leaderboards)
SOURCES = ("pyproject.toml", "setup.py", "README.md", "LICENSE", "llftc_bench", "configs")
SCRIPTS = ("llftc-run", "llftc-compare", "llftc-leaderboard", "llftc-plot", "llftc-tune")
MAKE = ("gymnasium.make('LLfTC-Kitchen-v0', obs_mode='state', control_mode='discrete', "
        "sim_backend='cpu', render_backend='none')")


def _run(args: list[str], cwd: Path, pythonpath: Path | None, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    proc = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{args} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built offline from a copy of the sources (so the tree gets no build/ folder)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
        else:
            shutil.copy2(path, src / name)
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "--no-index",
          "-w", str(tmp / "dist"), str(src)], cwd=tmp, pythonpath=None)
    (whl,) = (tmp / "dist").glob("llftc_bench-*.whl")
    return whl


@pytest.fixture(scope="module")
def site(wheel, tmp_path_factory) -> Path:
    """A scratch folder with the wheel installed in it (``pip install --target``), no deps."""
    target = tmp_path_factory.mktemp("site")
    _run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target", str(target), str(wheel)],
         cwd=target, pythonpath=None)
    return target


def test_wheel_holds_every_module_the_configs_and_the_metadata(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {p.relative_to(REPO).as_posix() for p in (REPO / "llftc_bench").rglob("*.py")}
    assert modules and modules <= names, f"missing from the wheel: {sorted(modules - names)}"
    configs = {"llftc_bench/" + p.relative_to(REPO).as_posix() for p in (REPO / "configs").rglob("*") if p.is_file()}
    assert "llftc_bench/configs/default.yaml" in configs and "llftc_bench/configs/tasks/pickup_apple.json" in configs
    assert configs <= names, f"missing from the wheel: {sorted(configs - names)}"
    assert "llftc_bench/py.typed" in names
    assert not [n for n in names if n.startswith("configs/")], "configs/ must not land at the top of site-packages"
    dist_info = f"llftc_bench-{_version()}.dist-info"
    assert f"{dist_info}/licenses/LICENSE" in names
    entry_points = zipfile.ZipFile(wheel).read(f"{dist_info}/entry_points.txt").decode()
    for script, module in zip(SCRIPTS, ("run", "compare", "leaderboard", "plot", "tune"), strict=True):
        assert f"{script} = llftc_bench.cli.{module}:main" in entry_points
    metadata = zipfile.ZipFile(wheel).read(f"{dist_info}/METADATA").decode()
    requires = [line.split(":", 1)[1].strip() for line in metadata.splitlines() if line.startswith("Requires-Dist:")]
    core = [r for r in requires if "extra ==" not in r]
    assert core and not [r for r in requires if "==" in r.split(";")[0]], f"pinned requirements: {requires}"
    assert {r.split("<")[0].split(">")[0] for r in core} == {
        "torch", "torchrl", "tensordict", "gymnasium", "mani-skill", "sapien", "numpy", "pyyaml", "tqdm", "quadprog"}


def _version() -> str:
    import llftc_bench

    return llftc_bench.__version__


def test_installed_wheel_works_outside_the_repository(site, tmp_path):
    """From a temporary directory, with only the scratch folder on PYTHONPATH: the wheel's copy
    is imported, registers the scenes on import, finds its own configs and builds a scene."""
    kitchen = yaml.safe_load((REPO / "configs" / "scenes" / "kitchen.yaml").read_text())
    script = textwrap.dedent(f"""
        import json, sys
        import llftc_bench
        light = not any(m in sys.modules for m in ("torch", "mani_skill", "sapien"))
        import gymnasium
        env = {MAKE}
        obs, _ = env.reset(seed=0)
        env.close()
        from llftc_bench import resources
        from llftc_bench.cli.build import git_commit
        from llftc_bench.config import DEFAULT_PRESET, load_preset, parse_cli
        from llftc_bench.env.llftc_env import LLfTCEnv
        e = LLfTCEnv("kitchen", "pickup_apple")
        td = e.reset(seed=0)
        e.close()
        cfg = parse_cli(["--method", "gem"])
        smoke = load_preset("configs/smoke.yaml")
        print(json.dumps({{
            "file": llftc_bench.__file__, "version": llftc_bench.__version__, "light": light,
            "obs_shape": list(obs.shape), "config_dir": str(resources.CONFIG_DIR),
            "source_root": None if resources.SOURCE_ROOT is None else str(resources.SOURCE_ROOT),
            "preset": str(DEFAULT_PRESET), "scenes": list(cfg.scenes), "epochs": cfg.epochs,
            "smoke_epochs": smoke.epochs, "agent_pos": td["agent_pos"].tolist(), "commit": git_commit(),
        }}))
    """)
    out = json.loads(_run([sys.executable, "-c", script], cwd=tmp_path, pythonpath=site).stdout.strip().splitlines()[-1])
    assert Path(out["file"]).is_relative_to(site), f"imported {out['file']}, not the wheel's copy under {site}"
    assert out["version"] == _version()
    assert out["light"], "import llftc_bench imported torch, ManiSkill or SAPIEN"
    assert out["obs_shape"][0] == 1  # one (CPU) sub-env
    assert Path(out["config_dir"]) == (site / "llftc_bench" / "configs").resolve()
    assert out["source_root"] is None and out["commit"] == "unknown"
    assert Path(out["preset"]).is_relative_to(site)
    default = yaml.safe_load((REPO / "configs" / "default.yaml").read_text())
    assert out["scenes"] == default["scenes"] and out["epochs"] == default["epochs"]
    assert out["smoke_epochs"] == yaml.safe_load((REPO / "configs" / "smoke.yaml").read_text())["epochs"]
    # the kitchen's start, within the seed's jitter of the shipped layout (configs/scenes/kitchen.yaml)
    start, jitter = kitchen["robot"]["position"], kitchen["jitter"]["position"]
    assert all(abs(a - b) <= jitter + 1e-3 for a, b in zip(out["agent_pos"][:2], start, strict=True))


def test_console_scripts_from_the_scratch_folder(site, tmp_path):
    """``pip install --target`` writes the console scripts to ``<target>/bin``; their shebang is
    this Python, so with the scratch folder on PYTHONPATH they run the wheel's copy."""
    for script in SCRIPTS:
        exe = site / "bin" / script
        assert exe.is_file() and os.access(exe, os.X_OK), f"no console script {exe}"
    run_help = _run([str(site / "bin" / "llftc-run"), "--help"], cwd=tmp_path, pythonpath=site).stdout
    assert "--method" in run_help and "configs/default.yaml" in run_help
    assert "--launcher" in _run([str(site / "bin" / "llftc-compare"), "--help"], cwd=tmp_path, pythonpath=site).stdout
    assert "--runs" in _run([str(site / "bin" / "llftc-leaderboard"), "--help"], cwd=tmp_path, pythonpath=site).stdout
    assert "--values" in _run([str(site / "bin" / "llftc-tune"), "--help"], cwd=tmp_path, pythonpath=site).stdout


# ----------------------------------------------------------------------------- in the tree


def test_import_is_light_and_registers_every_scene(tmp_path):
    script = ("import sys, llftc_bench, gymnasium; "
              "print(sorted(m for m in ('torch', 'mani_skill', 'sapien', 'torchrl') if m in sys.modules)); "
              "print(sorted(i for i in gymnasium.envs.registration.registry if i.startswith('LLfTC-')))")
    lines = _run([sys.executable, "-c", script], cwd=tmp_path, pythonpath=REPO).stdout.splitlines()
    assert lines[0] == "[]"
    from mani_skill.utils.registration import REGISTERED_ENVS

    import llftc_bench.sim.scene.household  # noqa: F401  (ManiSkill's real registrations of the same ids)

    scene_ids = [ids.HOUSEHOLD_ID, *ids.SCENE_IDS.values()]
    assert set(scene_ids) <= set(REGISTERED_ENVS)
    assert json.loads(lines[1].replace("'", '"')) == sorted(scene_ids)


def test_placeholder_builds_the_same_env_as_maniskills_registration(tmp_path):
    """The first ``gymnasium.make`` goes through the placeholder, the second through ManiSkill's
    own spec (household is imported by then): same wrappers, same first observation, and no
    warning (``-W error``: gymnasium warns when a registration overrides another)."""
    script = textwrap.dedent(f"""
        import gymnasium, torch, llftc_bench
        first = {MAKE}
        spec = gymnasium.envs.registration.registry["LLfTC-Kitchen-v0"]
        second = {MAKE}
        a, b = first.reset(seed=3)[0], second.reset(seed=3)[0]
        print(str(first) == str(second), torch.equal(a, b), spec.entry_point.func.__module__)
    """)
    out = _run([sys.executable, "-W", "error", "-c", script], cwd=tmp_path, pythonpath=REPO).stdout.split()
    assert out == ["True", "True", "mani_skill.utils.registration"]


def test_shipped_path_finds_the_repositorys_spelling_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resources.shipped_path("configs/smoke.yaml") == resources.CONFIG_DIR / "smoke.yaml"
    assert resources.shipped_path("configs/scenes/kitchen.yaml") == resources.CONFIG_DIR / "scenes" / "kitchen.yaml"
    # a user's own file wins over the shipped one; other paths are kept as given
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "smoke.yaml").write_text("epochs: 1\n")
    assert resources.shipped_path("configs/smoke.yaml") == Path("configs/smoke.yaml")
    assert resources.shipped_path("configs/nope.yaml") == Path("configs/nope.yaml")
    assert resources.shipped_path("my.yaml") == Path("my.yaml")
    # in this clone, the clone's own configs/
    assert resources.SOURCE_ROOT == REPO and resources.CONFIG_DIR == REPO / "configs"


def test_git_commit_is_dirty_for_code_changes_not_for_result_files(tmp_path, monkeypatch):
    """A sweep's clone holds result files under leaderboards/: they do not make the commit
    -dirty; a changed tracked code file does."""
    import subprocess

    from llftc_bench.cli import build
    git = ["git", "-C", str(tmp_path), "-c", "user.email=t@t", "-c", "user.name=t"]
    subprocess.run([*git, "init", "-q"], check=True)
    (tmp_path / "code.py").write_text("a = 1\n")
    (tmp_path / "leaderboards").mkdir()
    (tmp_path / "leaderboards" / "results.csv").write_text("x\n")
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-qm", "c"], check=True)
    head = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    monkeypatch.setattr(build, "REPO", tmp_path)
    (tmp_path / "leaderboards" / "results.csv").unlink()
    assert build.git_commit() == head
    (tmp_path / "code.py").write_text("a = 2\n")
    assert build.git_commit() == head + "-dirty"
