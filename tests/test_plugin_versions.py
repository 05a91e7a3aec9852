"""A plugin runs only in the LAMMPS it was built for, and says so otherwise
(docs/install.md, how the plugin loads).

* ``ludingplugin.so`` checks the LAMMPS it is loaded into through LAMMPS's C
  library interface before anything of its styles is loaded: in another
  version every style it registers stops with an error naming both
  versions, in ``lmp`` and in Python alike, and the process lives on.  These
  tests need plugins built for other LAMMPS versions: tools/check_wheels.py
  builds one per supported wheel and passes their folders in
  ``MESOCONTACT_OTHER_PLUGINS``.
* The Python package offers its plugin only to the LAMMPS it was built for
  (``mesocontact._lammps_hook``), and :func:`open_lammps` names both
  versions when no plugin fits.
"""

import importlib.metadata
import os
import subprocess
import sys

import pytest

from conftest import child_env, venv_command
from mesocontact import _lammps_hook

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir))
IMPACT = os.path.join(ROOT, "examples", "in.impact")
OTHERS = [p for p in os.environ.get("MESOCONTACT_OTHER_PLUGINS", "").split(os.pathsep) if p]
NO_OTHERS = ("needs plugins built for other LAMMPS versions in MESOCONTACT_OTHER_PLUGINS; "
             "tools/check_wheels.py builds them (one per supported wheel) and runs this")
MONTHS = "Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec".split()
#: every style the plugin registers (lammps_src/luding_styles.h's LUDING_STYLES)
ALL_STYLES = (("pair", "gran/luding"), ("fix", "wall/gran/luding"),
              ("fix", "GRAN_LUDING_COMPANION"), ("pair", "gran/luding/omp"),
              ("fix", "wall/gran/luding/omp"))


def date(number):
    return f"{number % 100} {MONTHS[number // 100 % 100 - 1]} {number // 10000}"


def built_for(folder):
    with open(os.path.join(folder, "built_for.txt")) as fh:
        number, text = fh.read().strip().split(" ", 1)
    return int(number), text


def this_lammps():
    """(version number, the lmp binary of this environment's LAMMPS run bare, its
    environment): the binary itself, not the wheel's ``lmp`` command, which
    would put this package's own plugin first."""
    import lammps
    binary = os.path.join(os.path.dirname(lammps.__file__), "lmp")
    if not os.path.exists(binary):    # LAMMPS's own module of a source build
        binary = venv_command("lmp")
    env = {k: v for k, v in child_env().items() if k != "LAMMPS_PLUGIN_PATH"}
    try:
        libmpi = [f for f in importlib.metadata.files("mpich") or [] if f.name == "libmpi.so.12"]
    except importlib.metadata.PackageNotFoundError:
        libmpi = []
    if libmpi:   # the 2025 wheel's lmp needs the mpich wheel's libmpi (its lmp command sets this)
        env["LD_LIBRARY_PATH"] = os.path.dirname(str(libmpi[0].locate()))
    with lammps.lammps(cmdargs=["-log", "none", "-screen", "none"]) as lmp:
        version = lmp.version()
    return version, binary, env


@pytest.mark.skipif(not OTHERS, reason=NO_OTHERS)
@pytest.mark.parametrize("folder", OTHERS)
def test_lmp_refuses_a_plugin_of_another_version_naming_both(folder, tmp_path):
    """examples/in.impact with only the other version's plugin on
    LAMMPS_PLUGIN_PATH: an ERROR naming both versions at ``pair_style``, exit
    status 1 (not a signal), nothing computed."""
    version, binary, env = this_lammps()
    other, other_text = built_for(folder)
    assert other != version, f"{folder} is built for this very LAMMPS"
    env["LAMMPS_PLUGIN_PATH"] = folder
    out = subprocess.run([binary, "-in", IMPACT, "-var", "quick", "1", "-log", "none"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 1, text[-2000:]
    assert "ERROR" in text and "cannot run in this LAMMPS" in text, text[-2000:]
    assert f"'{other_text}'" in text and f"'{date(version)}'" in text, text[-2000:]
    assert "chi =" not in text


#: a command for each style users type (the /omp ones included)
STYLE_COMMANDS = ("pair_style gran/luding", "pair_style gran/luding/omp",
                  "fix w all wall/gran/luding 100 500 100 0.05 xplane 0 NULL",
                  "fix w all wall/gran/luding/omp 100 500 100 0.05 xplane 0 NULL")


def _commands_after_loading(checker):
    """In a fresh Python process: a LAMMPS instance with our styles unloaded (the
    2025 wheel's own entry point loads them), ``plugin load checker``, then each
    of STYLE_COMMANDS.  Returns (the lines of the RAISED commands, the ALIVE
    line: 2*3 and the LAMMPS version, evaluated afterwards)."""
    code = f"""
import lammps
lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
for kind, name in {ALL_STYLES!r}:
    if lmp.has_style(kind, name):
        lmp.command(f"plugin unload {{kind}} {{name}}")
lmp.command("plugin load {checker}")
lmp.commands_string("atom_style sphere\\nregion b block 0 1 0 1 0 1\\ncreate_box 1 b")
for command in {STYLE_COMMANDS!r}:
    try:
        lmp.command(command)
        print("RAN", command)
    except Exception as error:
        print("RAISED", str(error).replace(chr(10), " "))
lmp.command("variable x equal 2*3")
print("ALIVE", lmp.extract_variable("x"), lmp.version())
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, env={k: v for k, v in os.environ.items()
                                           if k != "LAMMPS_PLUGIN_PATH"})
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    raised = [line for line in lines if line.startswith("RAISED")]
    assert len(raised) == len(STYLE_COMMANDS) and \
        not any(line.startswith("RAN") for line in lines), out.stdout
    alive = [line for line in lines if line.startswith("ALIVE")]
    assert alive and alive[0].split()[1] == "6.0", out.stdout
    return raised, alive[0]


@pytest.mark.skipif(not OTHERS, reason=NO_OTHERS)
@pytest.mark.parametrize("folder", OTHERS)
def test_python_gets_an_exception_from_a_plugin_of_another_version(folder):
    """In process: after ``plugin load`` of the other version's plugin every style
    it registers raises a LAMMPS exception naming both versions, and the
    instance (and Python) keep running."""
    raised, alive = _commands_after_loading(os.path.join(folder, "ludingplugin.so"))
    version = int(alive.split()[2])
    other_text = built_for(folder)[1]
    for line in raised:
        # the same ABI: our message; the other string ABI: LAMMPS's own, pointing to it
        assert (f"'{other_text}'" in line and f"'{date(version)}'" in line) or \
            "mesocontact plugin refused" in line, line


def test_a_checker_without_its_styles_library_refuses_every_style(tmp_path):
    """ludingplugin.so alone in a folder (its luding_styles.so missing): every
    style of the plugin's list (lammps_src/luding_styles.h), the /omp ones
    included, is registered as a refusal whose error says which file failed
    to load, in process, and the instance keeps running."""
    import mesocontact
    checker = os.path.join(os.path.dirname(mesocontact.__file__), "plugins", "ludingplugin.so")
    if not os.path.exists(checker):
        pytest.skip("mesocontact carries no plugin (installed with LUDING_BUILD_PLUGIN=OFF for a "
                    "LAMMPS with the styles compiled in: docs/install.md, route 4)")
    lonely = tmp_path / "ludingplugin.so"
    lonely.write_bytes(open(checker, "rb").read())
    raised, _ = _commands_after_loading(lonely)
    for line in raised:
        # LAMMPS's Python module before 2025 keeps 99 characters of a message
        assert "cannot run in this LAMMPS" in line or "mesocontact plugin refused" in line, line
    if all(len(line) > 300 for line in raised):    # the whole message: the reason too
        assert all(f"loading {tmp_path / 'luding_styles.so'} failed" in line
                   for line in raised), raised


def _installed_lammps_text():
    try:
        return importlib.metadata.version("lammps")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("this environment's LAMMPS module is not an installed distribution: "
                    "the entry point has no version to compare with")


def _pretend_built_for(monkeypatch, tmp_path, number):
    fake = tmp_path / "built_for.txt"
    fake.write_text(f"{number} {date(number)}\n")
    monkeypatch.setattr(_lammps_hook, "_BUILT_FOR", str(fake))


def test_the_entry_point_offers_the_plugin_only_to_the_lammps_it_was_built_for(
        monkeypatch, tmp_path, capsys):
    """The lammps.plugins entry point returns our folder for the environment's
    own LAMMPS version, and "" with a note naming both versions for another
    (with no plugin of the user's on LAMMPS_PLUGIN_PATH: that case is below)."""
    monkeypatch.delenv("LAMMPS_PLUGIN_PATH", raising=False)
    installed = _installed_lammps_text()
    year, month, day = (int(x) for x in installed.split(".")[:3])
    number = year * 10000 + month * 100 + day
    _pretend_built_for(monkeypatch, tmp_path, number)
    assert _lammps_hook.plugin_dir() == _lammps_hook.PLUGIN_DIR
    other = 20240829 if number != 20240829 else 20230802
    _pretend_built_for(monkeypatch, tmp_path, other)
    assert _lammps_hook.plugin_dir() == ""
    note = capsys.readouterr().err
    assert date(other) in note and installed in note and "not loaded" in note


def test_prepare_puts_our_folder_after_the_users_and_only_for_our_lammps(
        monkeypatch, tmp_path):
    installed = _installed_lammps_text()
    year, month, day = (int(x) for x in installed.split(".")[:3])
    _pretend_built_for(monkeypatch, tmp_path, year * 10000 + month * 100 + day)
    monkeypatch.setenv("LAMMPS_PLUGIN_PATH", "/users/own/plugins")
    _lammps_hook.prepare()
    assert os.environ["LAMMPS_PLUGIN_PATH"] == "/users/own/plugins:" + _lammps_hook.PLUGIN_DIR
    _lammps_hook.prepare()     # idempotent
    assert os.environ["LAMMPS_PLUGIN_PATH"] == "/users/own/plugins:" + _lammps_hook.PLUGIN_DIR
    _pretend_built_for(monkeypatch, tmp_path, 20230802 if year > 2023 else 20240829)
    monkeypatch.setenv("LAMMPS_PLUGIN_PATH", "/users/own/plugins")
    _lammps_hook.prepare()
    assert os.environ["LAMMPS_PLUGIN_PATH"] == "/users/own/plugins"


def test_a_users_own_plugin_on_the_path_goes_before_ours(monkeypatch, tmp_path):
    """A folder of LAMMPS_PLUGIN_PATH with a ludingplugin.so of the user's (e.g. built
    for their LAMMPS by cmake -DLAMMPS_SOURCE_DIR): neither the entry point nor
    prepare() offers ours (LAMMPS would keep whichever it loads first)."""
    installed = _installed_lammps_text()
    year, month, day = (int(x) for x in installed.split(".")[:3])
    _pretend_built_for(monkeypatch, tmp_path, year * 10000 + month * 100 + day)
    own = tmp_path / "own"
    own.mkdir()
    (own / "ludingplugin.so").write_bytes(b"")
    monkeypatch.setenv("LAMMPS_PLUGIN_PATH", str(own))
    assert _lammps_hook.plugin_dir() == ""
    _lammps_hook.prepare()
    assert os.environ["LAMMPS_PLUGIN_PATH"] == str(own)


def test_two_instances_at_once_get_the_styles_or_a_reason():
    """From LAMMPS 22 Jul 2025 on a plugin serves every instance of a process; before,
    only the first one that loaded it, and open_lammps says so for the second
    (in a fresh process: no other instance open).  Styles compiled into LAMMPS
    serve every instance."""
    code = """
from mesocontact.engines.lammps import open_lammps
from mesocontact import _lammps_hook
first = open_lammps()
try:
    second = open_lammps()
    print("BOTH", first.version(), second.has_style("pair", "gran/luding"))
except _lammps_hook.PluginMismatch as error:
    print("REFUSED", first.version(), error)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, env=child_env())
    assert out.returncode == 0, out.stdout + out.stderr
    words = out.stdout.split()
    if int(words[1]) >= 20250722 or _lammps_hook.built_for() is None:   # or compiled in
        assert words[0] == "BOTH" and words[2] == "True", out.stdout
    else:
        assert words[0] == "REFUSED" and "Close the other LAMMPS instances" in out.stdout


def test_open_lammps_names_both_versions_when_no_plugin_fits(tmp_path):
    """A real LAMMPS started with no plugin folder, from a package whose plugin
    was built for another version: PluginMismatch naming both.  In a fresh
    process: from LAMMPS 22 Jul 2025 on, plugins loaded once stay loaded for
    every later instance of the process."""
    installed = _installed_lammps_text()
    other = 20230802 if not installed.startswith("2023.8.2") else 20240829
    code = f"""
other = {other}
open({str(tmp_path / "built_for.txt")!r}, "w").write(f"{{other}} pretend {{other}}")
from mesocontact import _lammps_hook
_lammps_hook._BUILT_FOR = {str(tmp_path / "built_for.txt")!r}
import lammps
with lammps.lammps(cmdargs=["-log", "none", "-screen", "none"]) as bare:
    builtin = bare.has_style("pair", "gran/luding")    # no plugin folder: compiled in?
from mesocontact.engines.lammps import open_lammps
try:
    if builtin:
        raise SystemExit(print("BUILTIN"))
    open_lammps()
    print("OPENED")
except _lammps_hook.PluginMismatch as error:
    print("MISMATCH", other, error)
"""
    # our fake is in place before anything imports lammps (whose entry point,
    # in the 2025 wheel, asks mesocontact for its folder on import)
    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    words = out.stdout.split()
    if words[0] == "BUILTIN":
        pytest.skip("this LAMMPS has gran/luding compiled in (docs/install.md, route 4): "
                    "no plugin can be missing")
    assert words[0] == "MISMATCH", out.stdout
    year, month, day = (int(x) for x in installed.split(".")[:3])
    version = year * 10000 + month * 100 + day
    assert f"pretend {other}" in out.stdout and f"version {version}" in out.stdout
