"""Shared fixtures: paths and the example configs."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.fixture
def example1_dict() -> dict:
    """The shipped Houlston example-1 config as a mapping (a fresh copy per test)."""
    return yaml.safe_load((CONFIGS / "houlston_example1.yaml").read_text())


@pytest.fixture
def write_config(tmp_path):
    """Write a mapping as YAML into tmp_path and return the file's path."""
    def write(data: dict, name: str = "case.yaml") -> Path:
        path = tmp_path / name
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        return path
    return write
