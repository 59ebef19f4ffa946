"""Every validation rule of the spec and of the command line, one case each: exit 2 and one
line naming the file and the key (or the option) at fault, never a traceback.

Each rule is broken on its own in an otherwise valid spec, so that removing the check it
guards makes its case fail (the model would load, or fail somewhere else)."""

from __future__ import annotations

import shutil

import pytest
from conftest import MODELS

from closedchain.cli import main

FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"
GOOD = FIVE_BAR.read_text()
LOOP = '[[loops]]\nname = "closure"\nframes = ["left_tip", "right_tip"]\ntype = "point"\n'
WORLD_LOOP = '[[loops]]\nname = "closure"\nframes = ["left_tip", "world"]\ntype = "point"\n'
NOMINAL = "[nominal]"
PARAMS = "[parameters]   # link lengths [m]; `closedchain sweep` varies them\n"


def with_loop(text: str) -> str:
    """The five-bar spec with its loop table replaced by ``text``."""
    assert LOOP in GOOD
    return GOOD.replace(LOOP, text)


def top(line: str) -> str:
    """The five-bar spec with ``line`` added among its top-level keys."""
    return GOOD.replace('urdf = "five_bar.urdf"\n', f'urdf = "five_bar.urdf"\n{line}\n')


def instead_of(table: str, line: str) -> str:
    """The five-bar spec with the table ``[table]`` (up to the next one) replaced by the
    top-level ``line``."""
    start = GOOD.index(f"[{table}]")
    end = GOOD.index("\n[", start) + 1
    return top(line).replace(GOOD[start:end], "")


def with_parameter(line: str) -> str:
    """The five-bar spec with one more parameter line."""
    assert PARAMS in GOOD
    return GOOD.replace(PARAMS, PARAMS + line + "\n")


SPEC_RULES = [
    (GOOD.replace('name = "five_bar"\n', ""), "name: missing (required)"),
    (GOOD.replace('name = "five_bar"', 'name = " "'), "name: must be a non-empty string"),
    (GOOD.replace('urdf = "five_bar.urdf"', "urdf = 3"), "urdf: must be a non-empty string"),
    (GOOD.replace('urdf = "five_bar.urdf"', 'urdf = "example-robot-data:nope_robot"'),
     "urdf: example-robot-data has no robot 'nope_robot'"),
    (with_loop("loops = 3\n"), "loops: must be an array of tables"),
    (with_loop(LOOP.replace('frames = ["left_tip", "right_tip"]\n', "")),
     "loops[0].frames: missing (required)"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]', '["left_tip"]')),
     "loops[0].frames: must name exactly two frames"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]', '["left_tip", "left_tip"]')),
     "loops[0].frames: lists a name twice"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]', "[1, 2]")),
     "loops[0].frames[0]: must be a frame name or"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]',
                            '[{ frame = "left_tip", xyz = [0, 1] }, "right_tip"]')),
     "loops[0].frames[0].xyz: must be 3 numbers [m]"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]',
                            '[{ frame = "left_tip", rpy = [0, 0, "a"] }, "right_tip"]')),
     "loops[0].frames[0].rpy: must be 3 numbers [rad]"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]',
                            '[{ frame = "left_tip", xzy = [0, 0, 0] }, "right_tip"]')),
     "loops[0].frames[0].xzy: unknown key"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]',
                            '[{ frame = "nope", xyz = [0, 0, 0] }, "right_tip"]')),
     "loops[0].frames: no link or frame named 'nope'"),
    (with_loop(LOOP.replace('type = "point"', "type = 5")), "loops[0].type: unknown loop type"),
    (with_loop(LOOP.replace('type = "point"', 'type = "point"\nfoo = 1')),
     "loops[0].foo: unknown key"),
    (with_loop(LOOP + LOOP.replace('["left_tip", "right_tip"]', '["l2", "r2"]')),
     "loops[1].name: loop name 'closure' used twice"),
    (with_loop(LOOP.replace('["left_tip", "right_tip"]', '["world", "left_tip"]')),
     'loops[0].frames: put "world" second'),
    (with_loop(WORLD_LOOP + 'at = "here"\n'), "loops[0].at: must be \"nominal\""),
    (with_loop(WORLD_LOOP + "at = [0.0, 1.0]\n"), "loops[0].at: must be \"nominal\""),
    (with_loop(WORLD_LOOP + "at = [0.0, 1.0, nan]\n"), "loops[0].at: must be \"nominal\""),
    (with_loop(LOOP + "at = [0.0, 1.0, 0.0]\n"), 'loops[0].at: only for a loop to "world"'),
    (instead_of("actuation", "actuation = 3"),
     "actuation: must be a table"),
    (GOOD.replace('joints = ["j1", "j5"]', 'joints = ["j1", "j5"]\nmotors = 2'),
     "actuation.motors: unknown key"),
    (GOOD.replace('joints = ["j1", "j5"]', 'joints = ["j1", "j1"]'),
     "actuation.joints: lists a name twice"),
    (instead_of("end_effector", 'end_effector = "left_tip"'), "end_effector: must be a table"),
    (GOOD.replace('frame = "left_tip"\noutputs', "outputs"), "end_effector.frame: missing"),
    (GOOD.replace('outputs = ["x", "y"]', "outputs = []"),
     "end_effector.outputs: must list at least one output"),
    (GOOD.replace('outputs = ["x", "y"]', 'outputs = ["x", "y"]\nspeed = 1'),
     "end_effector.speed: unknown key"),
    (top('base = "floating"'), "base: must be 'fixed' or 'free'"),
    (top("length_scale = 0"), "length_scale: must be a positive number [m], got 0"),
    (top("length_scale = -1.5"), "length_scale: must be a positive number [m], got -1.5"),
    (top("length_scale = true"), "length_scale: must be a positive number"),
    (top('length_scale = "1"'), "length_scale: must be a positive number"),
    (top("length_scale = inf"), "length_scale: must be a positive number"),
    (GOOD[:GOOD.index("[nominal]")].replace('urdf = "five_bar.urdf"\n',
                                            'urdf = "five_bar.urdf"\nnominal = 3\n'),
     "nominal: must be a table of joint values"),
    (GOOD.replace("j1 = 1.7392", "j1 = nan"), "nominal.j1: must be a finite number"),
    (GOOD.replace("j1 = 1.7392", "j1 = true"), "nominal.j1: must be a finite number"),
    (GOOD.replace("j1 = 1.7392", "j1 = [1.0, \"a\"]"), "nominal.j1: must be a finite number"),
    (top("description = 3").replace('description = "Planar', '# "Planar'),
     "description: must be a string"),
    (top("locked = 3"), "locked: must be a table of joint values"),
    (GOOD + "\n[locked]\nj1 = \"a\"\n", "locked.j1: must be a finite number [rad or m], got"),
    (top("limits = 3"), "limits: must be a table of [lower, upper] pairs"),
    (GOOD + "\n[limits]\nj1 = [1.0]\n", "limits.j1: must be [lower, upper] [rad or m]"),
    (GOOD + "\n[limits]\nj1 = [1.0, \"a\"]\n",
     "limits.j1: must be a finite number [rad or m], got"),
    (GOOD + "\n[limits]\nj1 = [1.0, 0.5]\n", "limits.j1: lower 1 must be below upper 0.5"),
    (GOOD + "\n[limits]\nnope = [0.0, 1.0]\n", "limits.nope: no joint named 'nope'"),
    (GOOD + "\n[limits]\nj1 = [0.0, 1.0]\n",
     "limits.j1: 'j1' is a continuous joint; only revolute and prismatic joints take limits"),
    (instead_of("parameters", "parameters = 3"), "parameters: must be a table"),
    (with_parameter("L9 = 3"), "parameters.L9: must be a table"),
    (with_parameter('L9 = { set = [{ joint = "j2", origin = "x" }] }'),
     "parameters.L9.default: missing (required)"),
    (with_parameter('L9 = { default = "a", set = [{ joint = "j2", origin = "x" }] }'),
     "parameters.L9.default: must be a finite number, got"),
    (with_parameter('L9 = { default = 1.0, min = 2.0, max = 1.0, '
                    'set = [{ joint = "j2", origin = "x" }] }'), "parameters.L9: min 2.0 > max"),
    (with_parameter('L9 = { default = 3.0, max = 2.0, set = [{ joint = "j2", origin = "x" }] }'),
     "parameters.L9.default: 3.0 is outside [min, max]"),
    (with_parameter("L9 = { default = 1.0, set = [] }"),
     "parameters.L9.set: must be a non-empty list"),
    (with_parameter("L9 = { default = 1.0, set = [3] }"),
     "parameters.L9.set[0]: must be a table"),
    (with_parameter('L9 = { default = 1.0, set = [{ joint = "j2", frame = "left_tip", '
                    'origin = "x" }] }'), "parameters.L9.set[0]: give exactly one of"),
    (with_parameter('L9 = { default = 1.0, set = [{ joint = "j2", origin = "x", k = 1 }] }'),
     "parameters.L9.set[0].k: unknown key"),
    (with_parameter('L9 = { default = 1.0, unit = "m", set = [{ joint = "j2", '
                    'origin = "x" }] }'), "parameters.L9.unit: unknown key"),
]


@pytest.mark.parametrize("text,needle", SPEC_RULES, ids=[n.split(":")[0] + f"-{i}"
                                                          for i, (_, n) in enumerate(SPEC_RULES)])
def test_every_spec_rule(tmp_path, capsys, text, needle):
    assert text != GOOD
    shutil.copy(MODELS / "five_bar" / "five_bar.urdf", tmp_path / "five_bar.urdf")
    spec = tmp_path / "s.toml"
    spec.write_text(text)
    code = main(["info", str(spec)])
    out, err = capsys.readouterr()
    assert code == 2 and out == "", err
    assert f"closedchain: error: {spec}: " in err and needle in err, err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_the_rules_cases_are_valid_specs_otherwise(capsys):
    """The spec the rules break is itself valid (a case fails for its own reason only)."""
    assert main(["info", str(FIVE_BAR)]) == 0
    capsys.readouterr()


POSE = '{"j1": 1.7392, "j2": -1.0176, "j5": 1.3191, "j4": 1.8753}'


@pytest.mark.parametrize("argv,needle", [
    (["analyze", str(FIVE_BAR), "--q", POSE, "--guess", '{"j2": -1.0}'],
     "--guess: only makes sense with --assemble"),
    (["analyze", str(FIVE_BAR), "--q", '{"j1": 1.7392, "j5": 1.3191}', "--assemble",
      "--guess", "[1]"], "--guess: must be a JSON object"),
    (["analyze", str(FIVE_BAR), "--q", '{"j1": 1.7392, "j5": 1.3191}', "--assemble",
      "--guess", '{"j9": 0}'], "--guess: unknown joint 'j9'"),
    (["sweep", str(FIVE_BAR), "--param", "L1=0.5:0.7:0", "--out", "{tmp}/o"],
     "need finite bounds and N >= 1"),
    (["sweep", str(FIVE_BAR), "--param", "L1=0.5:inf:3", "--out", "{tmp}/o"],
     "need finite bounds and N >= 1"),
    (["sweep", str(FIVE_BAR), "--param", "L1=0.5:0.7:3", "--param", "L1=0.5:0.7:3",
      "--out", "{tmp}/o"], "a parameter is given twice"),
    (["sweep", str(FIVE_BAR), "--param", "L1=0.5:0.7:1.5", "--out", "{tmp}/o"],
     "expected LO:HI:N with numbers and a whole N"),
    (["sweep-results", "{tmp}/nothing"], "no sweep results here"),
])
def test_every_command_line_rule(tmp_path, capsys, argv, needle):
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and needle in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
