"""The ``sinewy`` command: plugins, run (modules, folders, GamePlugin, options), plugin commands,
and one-line errors."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest
from sinewy.core import discovery as discovery_module
from sinewy.core.cli import main

ROOT = Path(__file__).resolve().parents[2]
HELLO = ROOT / "examples" / "hello_ecs.py"


def only_entry_points(monkeypatch: pytest.MonkeyPatch, *names: str) -> None:
    real = importlib.metadata.entry_points(group=discovery_module.GROUP)
    kept = importlib.metadata.EntryPoints(ep for ep in real if ep.name in names)
    monkeypatch.setattr(discovery_module, "entry_points", lambda group: kept)


def sinewy(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("sinewy: error: ")
    return lines[0]


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


# sinewy plugins ------------------------------------------------------------------------


def test_plugins_lists_version_distribution_requirements_status(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    code, out, _ = sinewy(capsys, "plugins")
    lines = out.splitlines()
    assert lines[0].split() == ["NAME", "VERSION", "DISTRIBUTION", "REQUIRES", "STATUS"]
    assert lines[1].split() == ["core", "0.1.0", "sinewy-core", "-", "ok"]
    assert lines[2].split() == [
        "thirdparty-example", "1.2.3", "sinewy-thirdparty-example", "core", "ok"
    ]
    assert code == 0


def test_plugins_shows_failures_and_missing_requirements(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    for name, module in [
        ("acme-broken", "import acme_not_there\n"),
        ("acme-needy", "from sinewy.core.plugin import Plugin\n"
                       "class P(Plugin):\n    requires = (('physics', 'acme-physics'),)\n"),
    ]:
        mod = name.replace("-", "_") + "_mod"
        info = tmp_path / f"{name.replace('-', '_')}-0.1.dist-info"
        write(info / "METADATA", f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
        write(info / "entry_points.txt", f"[sinewy.plugins]\n{name[5:]} = {mod}:P\n")
        write(tmp_path / f"{mod}.py", module)
    monkeypatch.syspath_prepend(str(tmp_path))
    code, out, _ = sinewy(capsys, "plugins")
    rows = {line.split()[0]: line for line in out.splitlines()[1:]}
    assert "acme-broken" in rows["broken"]
    assert rows["broken"].endswith(
        "failed to load: ModuleNotFoundError: No module named 'acme_not_there'"
    )
    assert rows["needy"].endswith("missing requirement: physics (pip install acme-physics)")
    assert rows["core"].endswith("  ok")
    assert code == 1


def test_a_plugin_failing_to_add_its_command_is_reported_not_fatal(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    info = tmp_path / "acme_loud-0.1.dist-info"
    write(info / "METADATA", "Metadata-Version: 2.1\nName: acme-loud\nVersion: 0.1\n")
    write(info / "entry_points.txt", "[sinewy.plugins]\nloud = acme_loud_mod:P\n")
    write(tmp_path / "acme_loud_mod.py", '''
from sinewy.core.plugin import Plugin, hookimpl

class P(Plugin):
    @hookimpl
    def sinewy_cli_commands(self, subparsers):
        subparsers.add_parser("plugins")  # clashes with the built-in command
''')
    monkeypatch.syspath_prepend(str(tmp_path))
    code, out, _ = sinewy(capsys, "plugins")
    row = next(line for line in out.splitlines() if line.startswith("loud "))
    assert row.endswith(
        "failed to load: sinewy_cli_commands raised ArgumentError: argument COMMAND: "
        "conflicting subparser: plugins"
    )
    assert code == 1
    code, _, err = sinewy(capsys, "run", str(HELLO), "--plugins", "loud")
    assert code == 2
    assert "plugin 'loud' from acme-loud failed in sinewy_cli_commands" in one_line_error(err)


# sinewy run ----------------------------------------------------------------------------


def test_run_the_hello_example_headless(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = sinewy(
        capsys, "run", str(HELLO), "--headless", "--frames", "120", "--plugins", "core"
    )
    assert code == 0, err
    assert "hello_ecs: 1000 entities in a table, 5 systems (game and plugins)" in out
    assert "hello_ecs: 120 frames, 120 fixed steps, 2.000 s simulated" in out
    assert "frame  120:" in out
    again = sinewy(capsys, "run", str(HELLO), "--headless", "--frames", "120", "--plugins", "core")
    assert again == (code, out, err)  # headless runs are deterministic


def test_run_a_game_folder_with_a_game_plugin_and_relative_imports(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    game = tmp_path / "my game"
    write(game / "speed.py", "SPEED = 2.5\n")
    write(game / "game.py", '''
from sinewy.core.app import Stage
from sinewy.core.plugin import Plugin, hookimpl
from .speed import SPEED

class GamePlugin(Plugin):
    requires = ("core",)

    @hookimpl
    def sinewy_build(self, app):
        app.insert_resource([0.0], as_type=list)
        app.add_system(lambda app: app.resource(list).__setitem__(0, app.resource(list)[0] + SPEED))
        app.add_system(lambda app: print("distance", app.resource(list)[0]), Stage.SHUTDOWN)
''')
    code, out, err = sinewy(capsys, "run", str(game), "--headless", "--frames", "4",
                            "--plugins", "core")
    assert (code, out, err) == (0, "distance 10.0\n", "")


def test_run_a_package_folder_with_main(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    game = tmp_path / "pkg"
    write(game / "__init__.py", "GREETING = 'from the package'\n")
    write(game / "__main__.py", '''
from sinewy.core.app import Stage
from . import GREETING

def setup(app):
    app.add_system(lambda app: print(GREETING, app.time.frame), Stage.SHUTDOWN)

if __name__ == "__main__":
    raise SystemExit("not run as a script")
''')
    code, out, err = sinewy(capsys, "run", str(game), "--headless", "--frames", "3",
                            "--plugins", "core")
    assert (code, out, err) == (0, "from the package 3\n", "")


def test_run_options_and_configure_from_plugins(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = sinewy(
        capsys, "run", str(HELLO), "--headless", "--frames", "30", "--plugins",
        "thirdparty-example", "--greeting", "bonjour", "--fixed-dt", "0.05", "--stats",
    )
    assert code == 0, err
    assert "bonjour after 30 frames" in out  # the third-party plugin's option and shutdown hook
    assert "hello_ecs: 30 frames, 30 fixed steps, 1.500 s simulated" in out  # --fixed-dt
    assert "sinewy: 30 frames, 30 fixed steps of 0.05 s, 1.500 s game time" in out  # --stats


def test_a_plugin_can_load_other_kinds_of_game(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    info = tmp_path / "acme_scenes-2.0.dist-info"
    write(info / "METADATA", "Metadata-Version: 2.1\nName: acme-scenes\nVersion: 2.0\n")
    write(info / "entry_points.txt", "[sinewy.plugins]\nscenes = acme_scenes_mod:ScenePlugin\n")
    write(tmp_path / "acme_scenes_mod.py", '''
from sinewy.core.app import Stage
from sinewy.core.plugin import Plugin, hookimpl

class ScenePlugin(Plugin):
    @hookimpl
    def sinewy_load_game(self, path):
        if path.suffix != ".scene":
            return None
        words = path.read_text().split()
        if not words:
            raise ValueError(f"{path.name}: an empty scene")
        return lambda app: app.add_system(lambda app: print(*words), Stage.SHUTDOWN)
''')
    monkeypatch.syspath_prepend(str(tmp_path))
    scene = write(tmp_path / "hello.scene", "three little words")
    code, out, err = sinewy(capsys, "run", str(scene), "--headless", "--plugins", "scenes",
                            "--frames", "1")
    assert (code, out, err) == (0, "three little words\n", "")
    code, out, _ = sinewy(capsys, "run", str(HELLO), "--headless", "--plugins", "scenes",
                          "--frames", "1")
    assert code == 0 and "hello_ecs: 1 frames" in out  # other paths fall back to core
    write(tmp_path / "empty.scene", "")
    code, _, err = sinewy(capsys, "run", str(tmp_path / "empty.scene"), "--plugins", "scenes")
    assert code == 2
    assert one_line_error(err).endswith(
        "plugin 'scenes' from acme-scenes failed in sinewy_load_game: "
        "ValueError: empty.scene: an empty scene"
    )


def test_plugin_commands(capsys: pytest.CaptureFixture[str]) -> None:
    assert sinewy(capsys, "example-hello", "bob")[:2] == (0, "hello, bob\n")
    with pytest.raises(SystemExit):
        main(["--help"])
    help_text = capsys.readouterr().out
    for command in ("plugins", "run", "asset", "example-hello"):
        assert command in help_text


@pytest.mark.parametrize(
    ("files", "target", "message"),
    [
        ({}, "nope.py", "nope.py: no such file or folder"),
        ({"g.py": "X = 1\n"}, "g.py", "g.py: defines neither setup(app) nor a GamePlugin class"),
        ({"g.py": "setup = 3\n"}, "g.py", "g.py: setup must be a function setup(app)"),
        ({"g.py": "def setup():\n    pass\n"}, "g.py",
         "g.py: setup must be a function setup(app)"),
        ({"g.py": "from sinewy.core.plugin import Plugin\nclass GamePlugin(Plugin):\n"
                  "    def __init__(self, level):\n        pass\n"}, "g.py",
         "g.py: GamePlugin() must be constructible without arguments"),
        ({"g.py": "GamePlugin = 3\n"}, "g.py",
         "GamePlugin must be a sinewy.core.plugin.Plugin subclass"),
        ({"g.py": "import math\nmath.tau(\n"}, "g.py", "g.py: failed to import: SyntaxError"),
        ({"g.py": "import g_helper\n", "g_helper.py": "x = 1\ndef f(:\n"}, "g.py",
         "g.py: failed to import: SyntaxError: invalid syntax (g_helper.py:2)"),
        ({"g.py": "x = 1\nundefined_name\n"}, "g.py",
         "g.py: failed to import: NameError: name 'undefined_name' is not defined (g.py:2)"),
        ({"d/readme.txt": ""}, "d", "a game folder needs a game.py or __main__.py"),
        ({"g.txt": ""}, "g.txt", "g.txt: expected a .py module or a game folder"),
        ({"g.py": "def setup(app):\n    from sinewy.core.plugin import Plugin\n"
                  "    app.add_plugin(type('NeedsPhysicsPlugin', (Plugin,), "
                  "{'requires': ('physics',)}))\n"},
         "g.py", "requires plugin 'physics', which is not installed: pip install sinewy-physics"),
    ],
)
def test_run_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, files: dict[str, str], target: str,
    message: str,
) -> None:
    for name, text in files.items():
        write(tmp_path / name, text)
    code, _, err = sinewy(capsys, "run", str(tmp_path / target), "--headless", "--plugins", "core")
    assert code == 2
    assert message in one_line_error(err)


def test_run_with_a_failing_plugin_is_a_one_line_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    info = tmp_path / "acme_broken-0.1.dist-info"
    write(info / "METADATA", "Metadata-Version: 2.1\nName: acme-broken\nVersion: 0.1\n")
    write(info / "entry_points.txt", "[sinewy.plugins]\nbroken = acme_broken_mod:P\n")
    write(tmp_path / "acme_broken_mod.py", "raise RuntimeError('no GPU here')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    code, _, err = sinewy(capsys, "run", str(HELLO), "--headless", "--plugins", "broken")
    assert code == 2
    assert "plugin 'broken' from acme-broken failed to load" in one_line_error(err)
    assert "RuntimeError: no GPU here" in err
    code, _, err = sinewy(capsys, "run", str(HELLO), "--plugins", "nothing-like-it")
    assert code == 2 and "no installed plugin 'nothing-like-it'" in one_line_error(err)


def test_bad_arguments_exit_non_zero(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["run", str(HELLO), "--frames", "-3"], ["run", str(HELLO), "--fixed-dt", "0"]):
        with pytest.raises(SystemExit) as exited:
            main(argv)
        assert exited.value.code == 2
    assert "expected" in capsys.readouterr().err
    assert main([]) == 2


def test_the_console_script_runs_the_demo() -> None:
    script = Path(sys.executable).with_name("sinewy")
    done = subprocess.run(
        [str(script), "run", str(HELLO), "--headless", "--frames", "60", "--plugins", "core"],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "hello_ecs: 60 frames, 60 fixed steps" in done.stdout


def test_output_into_a_closed_pipe_ends_quietly() -> None:
    """``sinewy plugins | head -0`` style: the reader is gone; no BrokenPipeError trace."""
    import os
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)
    try:
        done = subprocess.run([str(Path(sys.executable).with_name("sinewy")), "plugins"],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(write)
    assert "BrokenPipeError" not in done.stderr, done.stderr
    assert done.returncode == 141


# errors a new user met; the schedule; plugin commands; pluggy dispatch --------------------------


def test_a_plugin_option_without_its_plugin_is_an_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out_gif = tmp_path / "out.gif"
    code, _, err = sinewy(capsys, "run", str(HELLO), "--headless", "--frames", "2",
                          "--plugins", "core", "--record", str(out_gif))
    assert code == 2 and not out_gif.exists()
    assert one_line_error(err) == (
        "sinewy: error: --record is an option of plugin 'render' (sinewy-render), which this run "
        "does not use (plugins: core): add it to --plugins, or leave --record out"
    )
    code, _, err = sinewy(capsys, "run", str(HELLO), "--headless", "--frames", "2",
                          "--plugins", "core", "--greeting", "hi")
    assert code == 2 and "--greeting is an option of plugin 'thirdparty-example'" in err


def test_a_game_importing_a_plugin_that_is_not_installed_says_what_to_install(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    write(tmp_path / "g.py", "import math\nfrom sinewy.physics.bodies import Body\n")
    code, _, err = sinewy(capsys, "run", str(tmp_path / "g.py"), "--plugins", "core")
    assert code == 2
    assert one_line_error(err) == (
        f"sinewy: error: {tmp_path / 'g.py'}: imports sinewy.physics, which is not installed: "
        "pip install sinewy-physics (g.py:2)"
    )
    write(tmp_path / "h.py", "from sinewy.core.nothing_like_it import x\n")  # installed, a typo
    code, _, err = sinewy(capsys, "run", str(tmp_path / "h.py"), "--plugins", "core")
    assert code == 2 and "failed to import: ModuleNotFoundError" in one_line_error(err)


def test_list_systems_prints_every_stage_in_run_order_with_plugins(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    game = write(tmp_path / "g.py", '''
import enum
from sinewy.core.app import OnEnter, Order, Stage, in_state

class Screen(enum.Enum):
    TITLE = 1
    PLAYING = 2

def late(app): pass
def first(app): pass
def play(app): pass
def title(app): pass

def setup(app):
    app.init_state(Screen.TITLE)
    app.add_system(late, Stage.INPUT, order=Order.LATE)
    app.add_system(first, Stage.INPUT, order=Order.FIRST)
    app.add_system(play, Stage.UPDATE, run_if=in_state(Screen.PLAYING))
    app.add_system(title, OnEnter(Screen.TITLE))
''')
    code, out, err = sinewy(capsys, "run", str(game), "--list-systems", "--plugins",
                            "input,render,thirdparty-example")
    assert code == 0, err
    rows = [line.split() for line in out.splitlines()]
    assert rows == [
        ["STARTUP"], ["(no", "systems)"],
        ["INPUT"],
        ["FIRST", "game", "g.first"],
        ["FIRST", "input", "sinewy.input.plugin.InputPlugin._read_input"],
        ["DEFAULT", "render", "sinewy.render.plugin.sync_system"],
        ["LATE", "game", "g.late"],
        ["UPDATE"],
        ["DEFAULT", "game", "g.play", "run_if=in_state(Screen.PLAYING)"],
        ["LAST", "render", "sinewy.render.plugin.end_step_system"],
        ["COLLISION"], ["(no", "systems)"],
        ["ANIMATION"], ["(no", "systems)"],
        ["RENDER"],
        ["DEFAULT", "thirdparty-example", "sinewy_thirdparty_example.count_frame"],
        ["LAST", "render", "sinewy.render.plugin.render_system"],
        ["SHUTDOWN"],
        ["DEFAULT", "input", "sinewy.input.plugin.InputPlugin._close_source"],
        ["OnEnter(Screen.TITLE)"],
        ["DEFAULT", "game", "g.title"],
    ]


def test_every_plugin_command_is_sinewy_name_and_its_own_script(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    scripts = [ep for ep in importlib.metadata.entry_points(group="console_scripts")
               if ep.name.startswith("sinewy-") and ep.dist.name.startswith("sinewy-")]
    assert {ep.name for ep in scripts} >= {"sinewy-fbx", "sinewy-anim"}
    for ep in scripts:
        plugin = ep.name.removeprefix("sinewy-")
        for main_of, argv in ((main, [plugin, "--help"]), (ep.load(), ["--help"])):
            with pytest.raises(SystemExit) as exited:
                main_of(argv)
            assert exited.value.code == 0
        via_sinewy, own = capsys.readouterr().out.split("usage: ")[1:]
        commands = {line.split()[0] for line in via_sinewy.splitlines()[5:] if line[:4] == " " * 4}
        assert commands and commands == {
            line.split()[0] for line in own.splitlines()[5:] if line[:4] == " " * 4
        }
    missing = tmp_path / "missing.snw"
    code, _, err = sinewy(capsys, "anim", "pose", str(missing), "-o", str(tmp_path / "o.obj"))
    assert code == 2 and err.count("\n") == 1 and "missing.snw" in err and "Traceback" not in err


def test_hooks_go_through_pluggy_and_a_failure_names_its_plugin(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name, body in (("first", ""), ("second", "tryfirst=True")):
        info = tmp_path / f"acme_{name}-1.0.dist-info"
        write(info / "METADATA", f"Metadata-Version: 2.1\nName: acme-{name}\nVersion: 1.0\n")
        write(info / "entry_points.txt", f"[sinewy.plugins]\n{name} = acme_{name}_mod:P\n")
        write(tmp_path / f"acme_{name}_mod.py", f'''
from sinewy.core.app import Stage
from sinewy.core.plugin import Plugin, hookimpl

class P(Plugin):
    @hookimpl({body})
    def sinewy_load_game(self, path):
        if path.suffix == ".scene":
            return lambda app: app.add_system(lambda app: print("{name}"), Stage.SHUTDOWN)

    @hookimpl
    def sinewy_configure(self, app, options):
        if "{name}" == "second" and options.frames == 13:
            raise ValueError("thirteen frames is bad luck")
''')
    monkeypatch.syspath_prepend(str(tmp_path))
    scene = write(tmp_path / "a.scene", "")
    code, out, err = sinewy(capsys, "run", str(scene), "--headless", "--frames", "1",
                            "--plugins", "first,second")
    assert (code, out) == (0, "second\n"), err  # tryfirst: pluggy's order, not the names'
    code, _, err = sinewy(capsys, "run", str(scene), "--headless", "--frames", "13",
                          "--plugins", "first,second")
    assert code == 2
    assert one_line_error(err) == (
        "sinewy: error: plugin 'second' from acme-second failed in sinewy_configure: "
        "ValueError: thirteen frames is bad luck"
    )


def test_a_games_own_plugin_replaces_the_discovered_one(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    game = write(tmp_path / "game" / "game.py", '''
from sinewy_thirdparty_example import ExamplePlugin, FrameCounter


class Mine(ExamplePlugin):  # the game's own version of the installed plugin
    pass


def setup(app):
    app.add_plugin(Mine())
    app.add_plugin(ExamplePlugin)  # a second copy, of the installed class, replaces it again...
    app.add_plugin(Mine())  # ...and the game's own wins
''')
    code, out, err = sinewy(capsys, "run", str(game.parent), "--headless", "--frames", "6",
                            "--greeting", "hi")
    assert code == 0, err
    assert out == "hi after 6 frames\n"  # one plugin counted the frames, and got the option
    code, out, _ = sinewy(capsys, "run", str(game.parent), "--list-systems")
    assert out.count("count_frame") == 1


def test_sinewy_run_gives_the_app_the_game_folder(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    game = write(tmp_path / "game" / "game.py", '''
from sinewy.core.app import App, resolve_path

AT_IMPORT = resolve_path("level.txt")


def setup(app):
    print(app.game_dir.name, AT_IMPORT.read_text(), app.resolve_path("level.txt").read_text())
''')
    write(game.parent / "level.txt", "level one")
    monkeypatch.chdir(tmp_path)
    code, out, err = sinewy(capsys, "run", "game", "--headless", "--frames", "1",
                            "--plugins", "core")
    assert (code, out) == (0, "game level one level one\n"), err
