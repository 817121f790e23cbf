"""The package list for setuptools; everything else is in pyproject.toml.

``configs/`` stays a top-level folder of the repository and ships inside the wheel as
``llftc_bench/configs`` (``llftc_bench/resources.py`` finds either): pyproject.toml cannot
list found packages and a mapped folder together, so both are listed here.
"""
from pathlib import Path

from setuptools import find_packages, setup

CONFIGS = Path(__file__).resolve().parent / "configs"
#: llftc_bench.configs -> configs, llftc_bench.configs.scenes -> configs/scenes, ...
CONFIG_PACKAGES = {
    ".".join(["llftc_bench", *d.relative_to(CONFIGS.parent).parts]): d.relative_to(CONFIGS.parent).as_posix()
    for d in [CONFIGS, *sorted(p for p in CONFIGS.rglob("*") if p.is_dir())]
}

setup(
    packages=[*find_packages(include=["llftc_bench", "llftc_bench.*"]), *CONFIG_PACKAGES],
    package_dir=CONFIG_PACKAGES,
    package_data={"llftc_bench": ["py.typed"], **{pkg: ["*.yaml", "*.json"] for pkg in CONFIG_PACKAGES}},
)
