"""Plugins: real entry-point discovery (the installed third-party example), requirement order,
missing and failing plugins, plugin sets, and the hookspecs."""

from __future__ import annotations

import importlib.metadata
import inspect
from pathlib import Path

import pluggy
import pytest
from sinewy.core import discovery as discovery_module
from sinewy.core import hookspecs
from sinewy.core.app import App, Stage
from sinewy.core.discovery import discover
from sinewy.core.plugin import (
    CorePlugin,
    DefaultPlugins,
    MinimalPlugins,
    MissingPluginError,
    Plugin,
    PluginCycleError,
    PluginError,
    PluginLoadError,
    Requirement,
    hookimpl,
)
from sinewy.core.registry import order_plugins


def only_entry_points(monkeypatch: pytest.MonkeyPatch, *names: str) -> None:
    """Restrict discovery to some of the really installed entry points of sinewy.plugins."""
    real = importlib.metadata.entry_points(group=discovery_module.GROUP)
    kept = importlib.metadata.EntryPoints(ep for ep in real if ep.name in names)
    monkeypatch.setattr(discovery_module, "entry_points", lambda group: kept)


def write_distribution(root: Path, name: str, version: str, entry: str, module: str) -> None:
    """A real installed distribution (a .dist-info folder) with a sinewy.plugins entry point."""
    info = root / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(f"[sinewy.plugins]\n{entry}\n")
    module_name = entry.split("=")[1].strip().split(":")[0]
    (root / f"{module_name}.py").write_text(module)


# third-party discovery, for real -----------------------------------------------------------


def test_the_installed_third_party_plugin_is_discovered_and_its_hooks_run() -> None:
    infos = {info.name: info for info in discover()}
    info = infos["thirdparty-example"]
    assert info.error is None, info.error
    assert (info.distribution, info.version) == ("sinewy-thirdparty-example", "1.2.3")
    plugin = info.plugin
    assert type(plugin).__module__ == "sinewy_thirdparty_example"
    assert (plugin.name, plugin.version, plugin.distribution) == (
        "thirdparty-example", "1.2.3", "sinewy-thirdparty-example"
    )
    assert infos["core"].plugin is not None and isinstance(infos["core"].plugin, CorePlugin)

    from sinewy_thirdparty_example import FrameCounter

    app = App([plugin], headless=True)
    app.run(frames=7)
    counter = app.resource(FrameCounter)
    assert counter.frames == 7
    assert counter.hooks == ["build", "startup", "shutdown"]


def test_discover_true_loads_every_installed_plugin(monkeypatch: pytest.MonkeyPatch) -> None:
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    app = App(discover=True, headless=True)
    assert [p.name for p in app.plugins] == ["core", "thirdparty-example"]
    app.run(frames=3)
    assert [p.name for p in app.plugins] == ["core", "thirdparty-example"]
    from sinewy_thirdparty_example import FrameCounter

    assert app.resource(FrameCounter).frames == 3


def test_plugin_sets(monkeypatch: pytest.MonkeyPatch) -> None:
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    assert [p.name for p in DefaultPlugins().plugins()] == ["core", "thirdparty-example"]
    assert [p.name for p in MinimalPlugins().plugins()] == ["core"]
    app = App([DefaultPlugins(), CorePlugin])  # the core plugin is not added twice
    assert [p.name for p in app.plugins] == ["core", "thirdparty-example"]


def test_a_plugin_added_on_its_own_wins_over_a_set_member(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    from sinewy_thirdparty_example import ExamplePlugin

    mine = ExamplePlugin()
    for plugins in ([DefaultPlugins(), mine], [mine, DefaultPlugins()]):
        app = App(plugins)
        assert app.plugin("thirdparty-example") is mine
        assert [p.name for p in app.plugins] == ["core", "thirdparty-example"]
    core = CorePlugin()
    assert App([core]).plugin("core") is core
    with pytest.raises(KeyError, match="no plugin 'render'"):
        App().plugin("render")


# failures while loading --------------------------------------------------------------------


def test_an_entry_point_that_fails_to_import_names_its_distribution(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_distribution(
        tmp_path, "acme-broken", "0.4", "broken = acme_broken_mod:Plugin",
        "import acme_missing_dependency\n",
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    info = next(i for i in discover() if i.name == "broken")
    assert info.plugin is None and (info.distribution, info.version) == ("acme-broken", "0.4")
    assert isinstance(info.error, PluginLoadError)
    assert info.error.distribution == "acme-broken"
    assert "plugin 'broken' from acme-broken failed to load" in str(info.error)
    assert "No module named 'acme_missing_dependency'" in str(info.error)
    only = importlib.metadata.EntryPoints(
        ep for ep in importlib.metadata.entry_points(group=discovery_module.GROUP)
        if ep.name in ("core", "broken")
    )
    monkeypatch.setattr(discovery_module, "entry_points", lambda group: only)
    with pytest.raises(PluginLoadError, match="from acme-broken failed to load"):
        App(discover=True)


def test_an_entry_point_that_is_not_a_plugin_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_distribution(
        tmp_path, "acme-odd", "1.0", "odd = acme_odd_mod:Thing", "class Thing:\n    pass\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    info = next(i for i in discover() if i.name == "odd")
    assert "gives Thing, expected a sinewy.core.plugin.Plugin subclass" in str(info.error)


class Exploding(Plugin):
    distribution = "acme-exploding"

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        raise ZeroDivisionError("division by zero in the build")


def test_an_exception_in_build_is_a_load_error_naming_the_distribution() -> None:
    app = App([Exploding()])
    with pytest.raises(PluginLoadError) as caught:
        app.build()
    assert str(caught.value) == (
        "plugin 'exploding' from acme-exploding failed in sinewy_build: "
        "ZeroDivisionError: division by zero in the build"
    )
    assert caught.value.distribution == "acme-exploding"
    assert isinstance(caught.value.__cause__, ZeroDivisionError)


class Misspelt(Plugin):
    @hookimpl
    def sinewy_biuld(self, app: App) -> None:
        pass


class WrongArguments(Plugin):
    @hookimpl
    def sinewy_startup(self, app: App, window: object) -> None:
        pass


def test_hooks_that_do_not_fit_the_specs_are_load_errors() -> None:
    with pytest.raises(PluginLoadError, match=r"plugin 'misspelt'.*unknown hook 'sinewy_biuld'"):
        App([Misspelt()]).build()
    with pytest.raises(PluginLoadError) as caught:
        App([WrongArguments()]).build()
    assert "\n" not in str(caught.value)
    assert "plugin 'wrongarguments' from no distribution: " in str(caught.value)
    assert "{'window'} are declared in the hookimpl but can not be found" in str(caught.value)


def test_a_plugin_may_add_hookspecs_in_its_build() -> None:
    class Specs:
        @hookspecs.hookspec
        def sinewy_extra(self, value: int) -> None:
            """Called by the test."""

    class Provider(Plugin):
        @hookimpl
        def sinewy_build(self, app: App) -> None:
            app.plugin_manager.add_hookspecs(Specs)

    class Consumer(Plugin):
        requires = ("provider",)

        def __init__(self) -> None:
            self.seen: list[int] = []

        @hookimpl
        def sinewy_extra(self, value: int) -> None:
            self.seen.append(value)

    consumer = Consumer()
    app = App([consumer, Provider()])
    app.build()
    app.plugin_manager.hook.sinewy_extra(value=3)
    assert consumer.seen == [3]


# requirements ----------------------------------------------------------------------------


def make(name: str, requires: tuple = (), log: list[str] | None = None) -> Plugin:
    def build(self: Plugin, app: App) -> None:
        log.append(f"build {name}")
        app.add_system(lambda app: log.append(f"system {name}"), Stage.STARTUP)

    def startup(self: Plugin, app: App) -> None:
        log.append(f"startup {name}")

    def shutdown(self: Plugin, app: App) -> None:
        log.append(f"shutdown {name}")

    members: dict = {"name": name, "requires": requires}
    if log is not None:
        members |= {
            "sinewy_build": hookimpl(build),
            "sinewy_startup": hookimpl(startup),
            "sinewy_shutdown": hookimpl(shutdown),
        }
    return type(f"{name.title()}Plugin", (Plugin,), members)()


def test_plugins_run_in_requirement_order() -> None:
    log: list[str] = []
    game = make("game", ("physics", "render"), log)
    physics = make("physics", (("render", "sinewy-render"), "core"), log)
    render = make("render", ("core",), log)
    app = App([game, physics, render], headless=True)
    app.run(frames=1)
    assert [p.name for p in app.plugins] == ["core", "render", "physics", "game"]
    assert log == [
        "build render", "build physics", "build game",
        "startup render", "startup physics", "startup game",
        "system render", "system physics", "system game",
        "shutdown game", "shutdown physics", "shutdown render",
    ]


def test_a_cycle_is_spelled_out() -> None:
    a, b, c = make("a", ("b",)), make("b", ("c",)), make("c", ("a",))
    with pytest.raises(PluginCycleError, match="cycle: a -> b -> c -> a"):
        order_plugins([a, b, c])
    with pytest.raises(PluginCycleError, match="cycle: selfish -> selfish"):
        App([make("selfish", ("selfish",))]).build()


def test_a_missing_requirement_names_the_pip_package() -> None:
    app = App([make("game", ("core", ("physics", "acme-physics")))])
    with pytest.raises(MissingPluginError) as caught:
        app.build()
    assert str(caught.value) == (
        "plugin 'game' requires plugin 'physics', which is not installed: "
        "pip install acme-physics"
    )
    assert caught.value.requirement == Requirement("physics", "acme-physics")
    with pytest.raises(MissingPluginError, match=r"pip install sinewy-nowhere$"):
        App([make("game", ("nowhere",))]).build()


def test_a_requirement_installed_but_not_added_says_so() -> None:
    with pytest.raises(MissingPluginError) as caught:
        App([make("game", ("thirdparty-example",))]).build()
    assert "is installed (sinewy-thirdparty-example 1.2.3) but not added to the App" in str(
        caught.value
    )


def test_names_and_requirements() -> None:
    class FancyThingPlugin(Plugin):
        requires = ("render", ("physics", "acme-physics"))

    plugin = FancyThingPlugin()
    assert plugin.name == "fancything"
    assert plugin.requirements == [
        Requirement("render", "sinewy-render"), Requirement("physics", "acme-physics")
    ]
    assert CorePlugin.name == "core" and CorePlugin.distribution == "sinewy-core"
    with pytest.raises(PluginError, match="two plugins are named 'core'"):
        App([make("core")])


# the hookspecs ---------------------------------------------------------------------------


def test_every_hook_is_prefixed_and_documents_when_and_firstresult() -> None:
    manager = pluggy.PluginManager(hookspecs.PROJECT)
    manager.add_hookspecs(hookspecs)
    names = [n for n, _ in inspect.getmembers(hookspecs, inspect.isfunction) if n.startswith("s")]
    assert set(names) >= {
        "sinewy_build", "sinewy_startup", "sinewy_shutdown", "sinewy_cli_commands",
        "sinewy_run_options", "sinewy_configure", "sinewy_load_game",
    }
    for name in names:
        caller = getattr(manager.hook, name)
        doc = " ".join(inspect.getdoc(getattr(hookspecs, name)).split())
        assert name.startswith("sinewy_") and doc.startswith("Called ")
        firstresult = caller.spec.opts["firstresult"]
        assert ("*firstresult*" in doc) == firstresult
        assert firstresult or "Every implementation runs." in doc


def test_a_bare_string_requires_is_one_requirement() -> None:
    class LonePlugin(Plugin):
        requires = "render"

    assert LonePlugin().requirements == [Requirement("render", "sinewy-render")]


def test_a_malformed_requirement_is_a_plugin_error_naming_the_plugin(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class WrongPlugin(Plugin):
        requires = (("physics", "acme-physics", "1.0"),)

    with pytest.raises(PluginError, match=r"plugin 'wrong': requires entry .*'1.0'.* expected"):
        App([WrongPlugin()]).build()
    write_distribution(
        tmp_path, "acme-wrong", "1.0", "wrongreq = acme_wrong_mod:Wrong",
        "from sinewy.core.plugin import Plugin\nclass Wrong(Plugin):\n    requires = (3,)\n",
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    info = next(i for i in discover() if i.name == "wrongreq")
    assert info.plugin is None and isinstance(info.error, PluginLoadError)
    assert "requires entry 3" in info.error.reason


# one manager per App; replacement; versions; package modules ----------------------------------


def test_an_app_builds_one_plugin_manager_and_its_hooks_run_in_requirement_order(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    made: list[pluggy.PluginManager] = []
    real_init = pluggy.PluginManager.__init__

    def counting_init(self: pluggy.PluginManager, project_name: str) -> None:
        made.append(self)
        real_init(self, project_name)

    monkeypatch.setattr(pluggy.PluginManager, "__init__", counting_init)
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    log: list[str] = []
    game = make("game", ("physics",), log)
    physics = make("physics", (), log)
    app = App([DefaultPlugins(), game, physics], headless=True)
    app.run(frames=1)
    assert made == [app.plugin_manager]
    assert {p.name for p in app.plugin_manager.get_plugins()} == {p.name for p in app.plugins}

    class Order:
        @hookspecs.hookspec
        def sinewy_test_order(self) -> list[str]:
            """Called by the test."""

    class Named(Plugin):
        def __init__(self, name: str, requires: tuple = ()) -> None:
            self.name, self.requires = name, requires

        @hookimpl
        def sinewy_test_order(self) -> str:
            return self.name

    other = App([Named("c", ("b",)), Named("b", ("a",)), Named("a")])
    other.plugin_manager.add_hookspecs(Order)
    assert other.plugin_manager.hook.sinewy_test_order() == ["c", "b", "a"]  # as added
    other.build()
    assert other.plugin_manager.hook.sinewy_test_order() == ["a", "b", "c"]


def test_a_subclass_of_an_installed_plugin_replaces_it(monkeypatch: pytest.MonkeyPatch) -> None:
    only_entry_points(monkeypatch, "core", "thirdparty-example")
    from sinewy_thirdparty_example import ExamplePlugin, FrameCounter

    class Louder(ExamplePlugin):
        @hookimpl
        def sinewy_startup(self, app: App) -> None:
            app.resource(FrameCounter).hooks.append("louder startup")

    assert Louder.name == "thirdparty-example"
    for plugins in ([DefaultPlugins(), Louder()], [Louder(), DefaultPlugins()]):
        app = App(plugins, headless=True)
        assert [type(p) for p in app.plugins] == [CorePlugin, Louder]
        app.run(frames=4)
        counter = app.resource(FrameCounter)
        assert counter.frames == 4  # one counting system, not two
        assert counter.hooks == ["build", "louder startup", "shutdown"]

    class Unrelated(Plugin):
        name = "thirdparty-example"

    with pytest.raises(PluginError, match="two plugins are named 'thirdparty-example'"):
        App([DefaultPlugins(), Unrelated()])


def test_every_plugin_gives_its_distribution_and_its_installed_version() -> None:
    infos = [info for info in discover() if info.plugin is not None]
    assert {info.name for info in infos} >= {"core", "render", "input", "anim", "fbx"}
    for info in infos:
        expected = (info.distribution, importlib.metadata.version(info.distribution))
        assert (info.plugin.distribution, info.plugin.version) == expected
        made = type(info.plugin)()  # as a game makes it, not through the entry point
        assert (made.name, made.distribution, made.version) == (info.name, *expected)
    assert MinimalPlugins().plugins()[0].version == importlib.metadata.version("sinewy-core")


PACKAGES = ("core", "render", "input", "anim", "offline", "fbx", "fonts", "collision", "audio",
            "gltf")


def test_package_modules_follow_the_one_rule() -> None:
    """Each package module is its docstring and one ``exports`` call: every exported name is
    the one its module defines, and importing the package loads none of its modules."""
    import ast
    import importlib
    import importlib.util
    import subprocess
    import sys

    for name in PACKAGES:
        spec = importlib.util.find_spec(f"sinewy.{name}")
        assert spec is not None and spec.origin and spec.origin.endswith("__init__.py"), name
        body = ast.parse(Path(spec.origin).read_text()).body
        assert isinstance(body[0], ast.Expr) and isinstance(body[0].value.value, str), name
        assert [type(node) for node in body[1:]] == [ast.ImportFrom, ast.Assign], spec.origin
        package = importlib.import_module(f"sinewy.{name}")
        assert package.__all__ and sorted(dir(package)) == package.__all__
        for public in package.__all__:
            value = getattr(package, public)
            assert getattr(value, "__name__", public) == public, (name, public)
        with pytest.raises(AttributeError, match="no attribute 'Nope'"):
            package.Nope  # noqa: B018
    code = ("import sys; import " + ", ".join(f"sinewy.{n}" for n in PACKAGES) +
            "; print(sorted(m for m in sys.modules if m.startswith('sinewy.') and "
            "m.count('.') > 1))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.strip()
    assert loaded == "['sinewy.core.exports']"
    from sinewy.render import Camera3D
    from sinewy.render.camera import Camera3D as defined

    assert Camera3D is defined
    with pytest.raises(ImportError):
        from sinewy.core.app import Plugin as _  # noqa: F401 (its one home is sinewy.core.plugin)


def test_a_hook_failure_names_the_plugin_it_came_from() -> None:
    from sinewy.core.registry import call_hook

    class Picky(Plugin):
        def __init__(self, name: str, fail: bool) -> None:
            self.name, self.fail = name, fail

        @hookimpl
        def sinewy_configure(self, app: App, options: object) -> None:
            if self.fail:
                raise ValueError(f"{self.name} refuses")

    import argparse

    app = App([Picky("calm", False), Picky("grumpy", True), Picky("quiet", False)])
    app.build()
    options = argparse.Namespace(fixed_dt=None, stats=False)  # what core's configure reads
    with pytest.raises(PluginLoadError) as caught:
        call_hook(app.plugin_manager, "sinewy_configure", app=app, options=options)
    assert caught.value.plugin == "grumpy"  # the three share one class: its code is not enough
    assert str(caught.value) == (
        "plugin 'grumpy' from no distribution failed in sinewy_configure: "
        "ValueError: grumpy refuses"
    )
