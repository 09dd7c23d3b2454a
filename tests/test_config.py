"""One config mechanism: every config a strict pydantic model with a description per field;
``--set`` validated through it; ``learners --markdown`` and ``schema`` built from the models."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import BaseModel

import hybrid_nav
from hybrid_nav.cli import main
from hybrid_nav.config import Config, apply_overrides
from hybrid_nav.errors import ConfigError
from hybrid_nav.neural.checkpoint import load_checkpoint
from hybrid_nav.neural.configs import LEARNER_CONFIGS

ROOT = Path(hybrid_nav.__file__).parent

# Dataclasses whose names say "config" but that are derived records, built positionally from a
# Config by code (never set by a user): mac's per-module record from MacConfig, the wrist
# camera's look record (a cache key) from PerceivingGraspConfig.
DERIVED_RECORDS = {"hybrid_nav.neural.mac._ModuleConfig", "hybrid_nav.sensing.grasp.LookConfig"}


def _package_classes() -> list[type]:
    """Every class defined in a module of the package (importing them all)."""
    out: list[type] = []
    for info in pkgutil.walk_packages([str(ROOT)], prefix="hybrid_nav."):
        module = importlib.import_module(info.name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if obj.__module__ == info.name:
                out.append(obj)
    return out


@pytest.fixture(scope="module")
def package_classes() -> list[type]:
    return _package_classes()


def _config_subclasses() -> list[type[Config]]:
    out, todo = [], [Config]
    while todo:
        cls = todo.pop()
        for sub in cls.__subclasses__():
            if sub.__module__.startswith("hybrid_nav.") and sub not in out:
                out.append(sub)
            todo.append(sub)
    return out


def test_every_config_class_is_a_strict_model_with_one_line_descriptions(package_classes):
    configs = _config_subclasses()  # after importing every module (the fixture)
    names = {c.__name__ for c in configs}
    # the ones the issue names: learners, controllers, sampler, behaviour and controller params
    assert {
        *(e.split(":")[1] for e in LEARNER_CONFIGS.values()),
        "ApproachGains",
        "DockGains",
        "IKGraspConfig",
        "PerceivingGraspConfig",
        "SamplerConfig",
        "ControllerParams",
        "BehaviourParams",
        "DockGainsParams",
    } <= names
    missing = []
    for cls in configs:
        assert cls.model_config.get("extra") == "forbid", cls
        for name, info in cls.model_fields.items():
            desc = info.description or ""
            if not desc.strip() or "\n" in desc:
                missing.append(f"{cls.__module__}.{cls.__qualname__}.{name}")
    assert not missing, f"fields without a one-line description: {missing}"


def test_no_config_is_left_a_dataclass(package_classes):
    left = [
        f"{c.__module__}.{c.__qualname__}"
        for c in package_classes
        if dataclasses.is_dataclass(c)
        and c.__name__.endswith(("Config", "Gains", "Params"))
        and f"{c.__module__}.{c.__qualname__}" not in DERIVED_RECORDS
    ]
    assert not left, f"configs still dataclasses: {left}"


def test_every_params_model_in_the_package_is_a_config(package_classes):
    """Behaviours' and controllers' ``Params`` (their scenario parameters) are Configs."""
    holders = [
        c
        for c in package_classes
        if isinstance(getattr(c, "Params", None), type) and issubclass(c.Params, BaseModel)
    ]
    assert len(holders) > 15
    assert not [c for c in holders if not issubclass(c.Params, Config)]


def test_learner_configs_import_without_torch():
    code = (
        "import sys, importlib\n"
        f"for e in {sorted(LEARNER_CONFIGS.values())!r}:\n"
        "    m, c = e.split(':'); getattr(importlib.import_module(m), c)()\n"
        "print('torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_learner_modules_use_the_torch_free_configs():
    from hybrid_nav.neural.base import learner_class

    for name in ("sarsa", "gaussian_ac", "homing"):  # numpy learners: no torch import here
        module, cls = LEARNER_CONFIGS[name].split(":")
        assert learner_class(name).Config is getattr(importlib.import_module(module), cls)


# ------------------------------------------------------------------------------- --set
def test_set_values_are_validated_by_the_model():
    from hybrid_nav.neural.configs.gaussian_ac import GaussianACConfig
    from hybrid_nav.neural.configs.sac_her import SacHerConfig

    cfg = GaussianACConfig()
    new = apply_overrides(cfg, ["gamma=0.5", "episodes=7", "actor_lr=1e-3"])
    assert (new.gamma, new.episodes, new.actor_lr) == (0.5, 7, 1e-3)
    assert apply_overrides(cfg, ["gamma=1"]).gamma == 1.0  # an int for a float
    assert apply_overrides(cfg, ["obs_scale=[1, 2, 3, 4]"]).obs_scale == (1.0, 2.0, 3.0, 4.0)
    assert apply_overrides(SacHerConfig(), ["target_entropy=null"]).target_entropy is None
    assert cfg == GaussianACConfig()  # a copy: the original unchanged
    bad = {
        "episodes=null": "expected int",
        "episodes=1.5": "expected int",
        "episodes=true": "expected int",
        "gamma=fast": "expected float",
        "obs_scale=[1, 2]": "obs_scale",
        "no_such=1": "unknown option",
        "obs_scale.x=1": "unknown option",
        "gamma": "expected KEY=VALUE",
    }
    for item, words in bad.items():
        with pytest.raises(ConfigError) as exc:
            apply_overrides(cfg, [item])
        msg = str(exc.value)
        assert "\n" not in msg and words in msg and item.split("=")[0] in msg, (item, msg)


@pytest.mark.parametrize(
    "item, words",
    [
        ("episodes=null", "--set episodes: expected int, got None"),
        ("no_such_key=1", "--set no_such_key: unknown option"),
        ("gamma=[0.9]", "--set gamma: expected float"),
        ("gamma.x=1", "--set gamma.x: unknown option"),
    ],
)
def test_cli_set_errors_are_one_line_exit_2(tmp_path, capsys, item, words):
    rc = main(
        [
            "train",
            "gaussian_ac",
            "--task",
            "pointmass",
            "--out",
            str(tmp_path / "x"),
            "--episodes",
            "1",
            "--quiet",
            "--set",
            item,
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("hybrid-nav: error: ") and words in err, err
    assert not (tmp_path / "x").exists()  # refused before anything was written


def _train(out: Path, *sets: str) -> tuple[dict, list, dict]:
    args = [
        "train",
        "gaussian_ac",
        "--task",
        "pointmass",
        "--seed",
        "5",
        "--quiet",
        "--episodes",
        "2",
        "--eval-every",
        "10",
        "--eval-episodes",
        "1",
        "--out",
        str(out),
    ]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    config = yaml.safe_load((out / "config.yaml").read_text())["config"]
    metrics = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    for m in metrics:
        m.pop("wall_s")
    ckpt = load_checkpoint(out / "checkpoint.npz")
    assert ckpt.config == config
    return config, metrics, ckpt.weights


@pytest.mark.slow
def test_a_set_override_changes_that_key_only(tmp_path):
    base_cfg, base_metrics, base_w = _train(tmp_path / "default")
    same_cfg, same_metrics, same_w = _train(tmp_path / "same", f"gamma={base_cfg['gamma']}")
    assert same_cfg == base_cfg and same_metrics == base_metrics  # the override path is inert
    assert all(np.array_equal(base_w[k], same_w[k]) for k in base_w)
    cfg, metrics, weights = _train(tmp_path / "set", "gamma=0.5")
    assert {k for k in cfg if cfg[k] != base_cfg[k]} == {"gamma"} and cfg["gamma"] == 0.5
    assert not all(np.array_equal(base_w[k], weights[k]) for k in base_w)  # and it acted


def test_checkpoint_configs_load_through_the_model():
    from hybrid_nav.neural.base import config_from_dict, config_to_dict, learner_class

    for path in sorted((ROOT / "checkpoints").glob("*.npz")):
        ck = load_checkpoint(path)
        if ck.learner not in ("sarsa", "gaussian_ac", "homing"):
            continue  # the torch learners' files: tests/neural/test_learned_controller.py
        cls = learner_class(ck.learner)
        stored = cls.checkpoint_config(ck.config)
        cfg = config_from_dict(cls.Config, stored, where=str(path))
        assert json.loads(json.dumps(config_to_dict(cfg))) == stored
        with pytest.raises(ConfigError, match=f"{path.name}: unknown key 'bogus'"):
            config_from_dict(cls.Config, {**stored, "bogus": 1}, where=str(path))


def test_replace_validates():
    from hybrid_nav.sim.sampling import SamplerConfig

    cfg = SamplerConfig().replace(decoys=[1, 2])
    assert cfg.decoys == (1, 2) and isinstance(cfg, SamplerConfig)
    with pytest.raises(ConfigError, match="decoys"):
        SamplerConfig().replace(decoys="many")
    with pytest.raises(ConfigError, match="unknown key 'nope'"):
        SamplerConfig().replace(nope=1)


# ------------------------------------------------------------------------------- listings
def _cli(*args: str) -> subprocess.CompletedProcess:
    code = (
        "import sys; from hybrid_nav.cli import main; rc = main(sys.argv[1:]); "
        "print('TORCH' if 'torch' in sys.modules else 'NO-TORCH', file=sys.stderr); "
        "sys.exit(rc)"
    )
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)


def test_learners_markdown_lists_every_field_without_torch():
    out = _cli("learners", "--markdown")
    assert out.returncode == 0, out.stderr
    assert out.stderr.strip().splitlines()[-1] == "NO-TORCH"
    text = out.stdout
    assert "(no documented config)" not in text  # every learner listed has its config here
    assert text.count("### `") == len(LEARNER_CONFIGS)
    for name, entry in LEARNER_CONFIGS.items():
        module, cls = entry.split(":")
        model = getattr(importlib.import_module(module), cls)
        section = text.split(f"### `{name}`")[1].split("### ")[0]
        assert "| field | type | default | description |" in section
        for field, info in model.model_fields.items():
            row = next(r for r in section.splitlines() if r.startswith(f"| `{field}` |"))
            assert info.description.replace("|", "\\|") in row


def test_learners_listing_unchanged_and_torch_free():
    out = _cli("learners")
    assert out.returncode == 0 and out.stderr.strip().splitlines()[-1] == "NO-TORCH"
    assert "sarsa  [dock]" in out.stdout and "shipped checkpoint sarsa_dock.npz" in out.stdout


# ------------------------------------------------------------------------------- schema
def _walk_properties(schema: dict) -> list[tuple[str, dict]]:
    found = []
    for where, node in [("Scenario", schema), *schema.get("$defs", {}).items()]:
        for key, prop in node.get("properties", {}).items():
            found.append((f"{where}.{key}", prop))
    return found


def test_schema_is_json_schema_every_field_described_and_shipped_scenarios_fit(tmp_path, capsys):
    out = tmp_path / "scenario.schema.json"
    assert main(["schema", "--out", str(out)]) == 0
    schema = json.loads(out.read_text())
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == schema
    assert schema["$schema"].endswith("2020-12/schema") and schema["type"] == "object"
    assert schema["additionalProperties"] is False and "source" not in schema["properties"]
    props = _walk_properties(schema)
    assert len(props) > 60
    assert not [k for k, p in props if not p.get("description")]
    scenarios = sorted((ROOT / "scenarios").glob("*.yaml"))
    assert scenarios
    try:
        import jsonschema
    except ImportError:  # structure only: every shipped scenario's keys are in the schema
        for path in scenarios:
            assert set(yaml.safe_load(path.read_text())) <= set(schema["properties"]), path
        return
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in scenarios:
        errors = [e.message for e in validator.iter_errors(yaml.safe_load(path.read_text()))]
        assert not errors, (path.name, errors[:3])
    wrong = {"episodes": "3", "world": {"arena": {"size": [6, 6], "colour": "red"}}}
    messages = " ".join(e.message for e in validator.iter_errors(wrong))
    assert "'3' is not of type 'integer'" in messages and "'colour'" in messages


def test_schema_out_is_written_atomically(tmp_path, monkeypatch):
    from hybrid_nav import fileio

    out = tmp_path / "s.json"
    out.write_text("old")

    def broken(*_: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(fileio.os, "replace", broken)
    with pytest.raises(OSError):
        main(["schema", "--out", str(out)])
    assert out.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["s.json"]


def test_schema_models_describe_the_same_fields_as_the_scenario():
    from hybrid_nav.scenario import Scenario

    seen: set[type] = set()

    def walk(model: type[BaseModel]) -> None:
        if model in seen:
            return
        seen.add(model)
        for key, info in model.model_fields.items():
            assert info.description, f"{model.__name__}.{key}"
            for t in _types(info.annotation):
                if isinstance(t, type) and issubclass(t, BaseModel):
                    walk(t)

    walk(Scenario)
    assert len(seen) > 10


def _types(annotation: object) -> list[object]:
    import typing

    out, todo = [], [annotation]
    while todo:
        t = todo.pop()
        out.append(t)
        todo.extend(typing.get_args(t))
    return out
