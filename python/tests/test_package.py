"""The installed package exposes the native module under its public names."""

import tomllib
from pathlib import Path

import flexkin


def test_version_matches_the_rust_workspace() -> None:
    # The native module reports the Cargo version it was built from; a stale or foreign
    # extension module in the tree would disagree with the workspace manifest.
    manifest = Path(__file__).resolve().parents[2] / "Cargo.toml"
    version = tomllib.loads(manifest.read_text())["workspace"]["package"]["version"]
    assert flexkin.__version__ == version


def test_all_names_exist() -> None:
    for name in flexkin.__all__:
        assert hasattr(flexkin, name), name
