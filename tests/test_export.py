"""Self-contained policy files: the export round trip (train tiny, export, act from another folder with the
training files gone), the weight encodings against hand computation, and each bad file's error."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import torch

from cleannav.checkpoints import CheckpointError, save_checkpoint
from cleannav.d3qn.policy_file import export_policy, load_robot
from cleannav.evaluation.policies import make_policy
from cleannav.fcrno2.network import load_fcrno2, model_config_dict
from cleannav.policy_format import FORMAT_VERSION, INT8_MIN_ELEMENTS, POLICY_KIND, decode, encode
from envs import load_world
from modules.fcrn import make_fcrn
from tests.recipe_runner import run_here

ROOT = Path(__file__).resolve().parents[1]


def q_values(policy, world) -> torch.Tensor:
    env = policy.make_env(world, 10)
    try:
        td = env.reset()
        return policy.actor(td)["action_value"].detach()
    finally:
        env.close()


def _own_copy(trained_run: Path, folder: Path) -> Path:
    """The trained run copied to `folder`, its checkpoint's paths (out, world, FCRNO2) pointing into the copy: hiding
    the copy hides every file its config names, and the shared run stays whole."""
    shutil.copytree(trained_run, folder)
    path = folder / "d3qn" / "checkpoint.pt"
    state = torch.load(path, weights_only=True)
    config = state["config"]
    config["out"], config["world"] = str(folder / "d3qn"), str(folder / "tiny.yaml")
    config["perception"]["checkpoint"] = str(folder / "fcrno2" / "checkpoint.pt")
    torch.save(state, path)
    return folder


def test_export_then_act_from_another_folder_with_the_training_files_gone(trained_run, tmp_path):
    trained_run = _own_copy(trained_run, tmp_path / "run")
    world = load_world(trained_run / "tiny.yaml")
    torch.manual_seed(0)
    expected = q_values(make_policy(str(trained_run / "d3qn" / "checkpoint.pt")), world)
    exported = {e: export_policy(trained_run / "d3qn", tmp_path / f"robot_{e}.pt", e) for e in ("fp32", "int8")}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(trained_run / "tiny.yaml", elsewhere / "tiny.yaml")
    for encoding, path in exported.items():
        shutil.move(path, elsewhere / path.name)
    hidden = trained_run.with_name(trained_run.name + "_hidden")
    trained_run.rename(hidden)  # neither the training checkpoint nor its FCRNO2 is where the config says
    try:
        torch.manual_seed(0)
        assert torch.equal(q_values(make_policy(str(elsewhere / "robot_fp32.pt")), world), expected)
        torch.manual_seed(0)
        close = q_values(make_policy(str(elsewhere / "robot_int8.pt")), world)
        assert torch.allclose(close, expected, rtol=0.05, atol=0.05 * float(expected.abs().max()))
        robot = load_robot(elsewhere / "robot_int8.pt")
        assert robot.training["summary"]["episodes"] == 2 and len(robot.training["rewards"]) == 2
        assert "optimizer" not in torch.load(elsewhere / "robot_int8.pt", weights_only=True)
        done = run_here(
            "evaluate",
            "world=tiny.yaml",
            "policies=[robot_int8.pt,random]",
            "runs=1",
            "max_steps=15",
            "out=eval",
            "progress_bars=false",
            cwd=elsewhere,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        assert "| robot_int8 |" in done.stdout and (elsewhere / "eval" / "results.json").exists()
    finally:
        hidden.rename(trained_run)


def test_encodings_against_hand_computation():
    weight = torch.zeros(1024, INT8_MIN_ELEMENTS // 1024)
    weight[0, :3] = torch.tensor([1.27, -0.635, 0.004])  # row scale 1.27 / 127 = 0.01
    small = torch.tensor([0.1, -0.3])
    weights = {"big": weight, "small": small, "steps": torch.tensor(7)}
    int8 = encode(weights, "int8")
    assert int8["big"]["int8"].dtype == torch.int8 and int8["small"].dtype == torch.float16
    assert int8["big"]["int8"][0, :3].tolist() == [127, -64, 0]  # -63.5 rounds to even; 0.4 to 0
    back = decode(int8)
    assert back["big"][0, :3].tolist() == pytest.approx([1.27, -0.64, 0.0], abs=1e-6)
    assert back["small"].dtype == torch.float32 and back["small"].tolist() == pytest.approx([0.1, -0.3], abs=2e-4)
    assert back["steps"].item() == 7
    assert torch.equal(decode(encode(weights, "fp32"))["big"], weight)
    with pytest.raises(ValueError, match="weights: expected one of fp32, fp16, compact, int8, got 'int4'"):
        encode(weights, "int4")
    compact = encode({"m.head.value.0.weight": weight, "m.head.advantage.0.weight": weight}, "compact")
    assert compact["m.head.value.0.weight"]["int8"].dtype == torch.int8  # the value stream: never an action
    assert compact["m.head.advantage.0.weight"].dtype == torch.float16


def test_a_compact_file_acts_as_its_fp16_file(trained_run, tmp_path):
    """`compact` stores the value stream as int8; Q = V + A - mean(A), so the greedy actions are the fp16 file's,
    and writing a policy file again in another encoding keeps its training record and provenance."""
    fp16 = export_policy(trained_run / "d3qn", tmp_path / "fp16.pt", "fp16")
    compact = export_policy(fp16, tmp_path / "compact.pt", "compact")
    assert compact.stat().st_size < fp16.stat().st_size
    again = load_robot(compact)
    assert again.training == load_robot(fp16).training and again.provenance["source"]["exported_from"]
    world = load_world(trained_run / "tiny.yaml")
    actions = {}
    for name, path in (("fp16", fp16), ("compact", compact)):
        policy = make_policy(str(path))
        env = policy.make_env(world, 40)
        env.set_seed(0)
        actions[name] = env.rollout(40, policy)["action"]
        env.close()
    assert torch.equal(actions["fp16"], actions["compact"])


def test_export_recipe_writes_a_small_file(trained_run, tmp_path):
    done = run_here("export", f"run={trained_run / 'd3qn'}", f"out={tmp_path / 'robot.pt'}")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "(compact); trained 2 episodes" in done.stdout
    assert (tmp_path / "robot.pt").stat().st_size < (trained_run / "d3qn" / "checkpoint.pt").stat().st_size / 3


def test_a_robot_trained_on_ground_truth_acts_on_the_eyes_it_is_exported_with(trained_run, tmp_path):
    """The same Q-network relabelled as trained on ground-truth views, exported with the run's FCRNO2 as its eyes,
    acts as the FCRNO2 robot does, and its file keeps the perception it trained with."""
    state = torch.load(trained_run / "d3qn" / "checkpoint.pt", weights_only=True)
    eyes = state["config"]["perception"]["checkpoint"]
    state["config"]["perception"] = {"name": "ground_truth"}
    truth = save_checkpoint(tmp_path / "truth.pt", state)
    assert load_robot(truth).fcrno2 is None
    seeing = export_policy(truth, tmp_path / "seeing.pt", "fp32", eyes=eyes)
    robot = load_robot(seeing)
    assert robot.config["perception"] == {"name": "fcrno2", "checkpoint": eyes, "precision": "auto"}
    assert robot.training["perception"] == {"name": "ground_truth"} and robot.fcrno2 is not None
    world = load_world(trained_run / "tiny.yaml")
    torch.manual_seed(0)
    expected = q_values(make_policy(str(trained_run / "d3qn" / "checkpoint.pt")), world)
    torch.manual_seed(0)
    assert torch.equal(q_values(make_policy(str(seeing)), world), expected)


def test_eyes_of_another_image_size_are_refused_before_anything_is_written(trained_run, tmp_path):
    wide = make_fcrn("cpu", L=2, width=0.125, input_size=(64, 80), output_size=(32, 40))
    other = save_checkpoint(
        tmp_path / "wide.pt", {"kind": "fcrno2", "model": wide.state_dict(), "model_config": model_config_dict(wide)}
    )
    with pytest.raises(CheckpointError, match=r"eyes: .*wide\.pt hands on \(32, 40\) \(H, W\) images"):
        export_policy(trained_run / "d3qn", tmp_path / "robot.pt", "fp32", eyes=other)
    assert not (tmp_path / "robot.pt").exists()


@pytest.fixture
def policy_state(trained_run, tmp_path) -> dict:
    return torch.load(export_policy(trained_run / "d3qn", tmp_path / "good.pt", "fp16"), weights_only=True)


@pytest.mark.parametrize(
    "change, message",
    [
        (
            lambda s: s.update(format_version=FORMAT_VERSION + 1),
            rf"bad\.pt: field 'format_version' is {FORMAT_VERSION + 1}; this CleanNav reads format {FORMAT_VERSION}",
        ),
        (lambda s: s.pop("fcrno2"), r"bad\.pt: field 'fcrno2' is missing"),
        (lambda s: s["config"]["model"].pop("views"), r"bad\.pt: field 'config\.model\.views' is missing"),
        (lambda s: s.update(encoding="int4"), r"bad\.pt: field 'encoding' is 'int4'"),
        (lambda s: s.update(fcrno2=None), r"bad\.pt: field 'fcrno2' holds no FCRNO2 weights"),
        (lambda s: s.update(kind="fcrno2"), r"bad\.pt: kind is 'fcrno2', expected a 'cleannav_policy' or 'd3qni2'"),
        (
            lambda s: s["fcrno2"]["model"].pop(next(iter(s["fcrno2"]["model"]))),
            r"bad\.pt: field 'fcrno2\.model' does not fit its model_config",
        ),
    ],
)
def test_a_bad_policy_file_names_the_file_and_the_field(policy_state, tmp_path, change, message):
    change(policy_state)
    bad = save_checkpoint(tmp_path / "bad.pt", policy_state)
    with pytest.raises(CheckpointError, match=message):
        load_robot(bad)


def test_a_truncated_policy_file_is_clear(trained_run, tmp_path):
    good = export_policy(trained_run / "d3qn", tmp_path / "good.pt")
    (tmp_path / "cut.pt").write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(CheckpointError, match=r"cut\.pt: not a readable checkpoint \(truncated"):
        load_robot(tmp_path / "cut.pt")
    assert POLICY_KIND == torch.load(good, weights_only=True)["kind"]


def test_a_policy_file_is_the_perception_of_a_new_training(trained_run, tmp_path):
    """perception.checkpoint may name a policy file: its FCRNO2, weight for weight (fp32 export), is loaded."""
    robot = export_policy(trained_run / "d3qn", tmp_path / "robot.pt", "fp32")
    held, original = load_fcrno2(robot).state_dict(), load_fcrno2(trained_run / "fcrno2" / "checkpoint.pt").state_dict()
    assert held.keys() == original.keys() and all(torch.equal(held[k], original[k]) for k in held)
    state = torch.load(robot, weights_only=True)
    state["fcrno2"] = None
    with pytest.raises(CheckpointError, match=r"blind\.pt: field 'fcrno2' holds no FCRNO2 weights"):
        load_fcrno2(save_checkpoint(tmp_path / "blind.pt", state))


def test_a_robot_loads_in_one_pass_reading_its_file_once(trained_run, tmp_path, monkeypatch):
    """`load_robot` reads a policy file once and checks its kind and format once; the FCRNO2 and the actor then
    decode their own sections of it."""
    import cleannav.policy_format as policy_format

    path = export_policy(trained_run / "d3qn", tmp_path / "robot.pt", "compact")
    reads, checks, real_load, real_check = [], [], torch.load, policy_format.check_format
    monkeypatch.setattr(torch, "load", lambda *a, **k: reads.append(a[0]) or real_load(*a, **k))
    monkeypatch.setattr(policy_format, "check_format", lambda *a: checks.append(a[0]) or real_check(*a))
    robot = load_robot(path)
    assert reads == [path] and checks == [path]
    assert robot.fcrno2 is not None and all(
        not v.is_floating_point() or v.dtype == torch.float32 for v in robot.actor.values()
    )


def _value_stream(state: dict) -> str:
    return next(k for k, v in state["actor"].items() if isinstance(v, dict))


@pytest.mark.parametrize(
    "change, message",
    [
        (
            lambda s: s["actor"][_value_stream(s)].update(scale=s["actor"][_value_stream(s)]["scale"][:-1]),
            r"generalist\.pt: field 'actor\..*\.scale' has shape \(511,\); its int8 rows \(512, 8320\) need one",
        ),
        (
            lambda s: s["actor"][_value_stream(s)].pop("scale"),
            r"generalist\.pt: field 'actor\..*\.scale' is missing or not a tensor",
        ),
        (lambda s: s.update(actor=[1, 2]), r"generalist\.pt: field 'actor' is a list, not a mapping"),
        (lambda s: s.update(config="x"), r"generalist\.pt: field 'config\.perception\.name' is missing"),
        (
            lambda s: (
                next(v for v in s["actor"].values() if isinstance(v, torch.Tensor) and v.is_floating_point())
                .view(-1)[0]
                .fill_(float("nan"))
            ),
            r"generalist\.pt: field 'actor\..*' holds NaN or infinite weights",
        ),
    ],
)
def test_a_policy_file_with_weights_of_the_wrong_type_shape_or_value_names_the_field(tmp_path, change, message):
    state = torch.load(ROOT / "pretrained" / "generalist.pt", weights_only=True)
    change(state)
    bad = save_checkpoint(tmp_path / "generalist.pt", state)
    with pytest.raises(CheckpointError, match=message):
        load_robot(bad)
