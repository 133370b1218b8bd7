"""Every package.xml declares what its package imports (issue #14). ROS-free and fast.

For each package ``src/<pkg>``, the imports of its code (``src/<pkg>/<pkg>/**/*.py``) must be
declared in its ``package.xml`` as ``depend`` or ``exec_depend``, and the imports of its tests
(``src/<pkg>/test/**/*.py``) as ``depend``, ``exec_depend`` or ``test_depend``:

* a project package under its own name (``plant_sim_node``),
* a ROS package under its own name (``rclpy``, ``nav_msgs``, ...: ``ROS_PACKAGES``),
* a third-party library under its rosdep key (``numpy`` -> ``python3-numpy``: ``THIRD_PARTY``).

The standard library (``sys.stdlib_module_names``), relative imports, the package itself and
the helper modules next to a test are not dependencies.  Every other import is an error until
it is in one of the tables, so a new library cannot slip in undeclared.  Besides ``import``
statements, these count as imports:

* ``importlib.import_module('x.y')`` / ``pytest.importorskip('x')`` with a literal name,
* a message type string ``'pkg/msg/Type'`` (``autoflight_common.ros.messages`` and the
  recorder load message classes from such strings),
* the module strings of the registry (``autoflight_common/registry.py``: ``'plant_sim_node.step:...'``):
  the graph and the headless loop of ``autoflight_bringup`` import them (``LOADED_BY``).
"""
import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'src'

#: top-level Python module -> rosdep key (rosdistro's rosdep/python.yaml; the ``*-pip`` keys
#: that rosdistro does not have are defined in this repository's rosdep.yaml)
THIRD_PARTY = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    'sympy': 'python3-sympy',
    'matplotlib': 'python3-matplotlib',
    'pymap3d': 'python3-pymap3d',
    'pytest': 'python3-pytest',
    'hypothesis': 'python3-hypothesis',
    'rosbags': 'python3-rosbags-pip',
    'mcap_ros2': 'mcap-ros2-support',
    'mcap': 'python3-mcap-pip',           # rosdep.yaml
    'jsbsim': 'python3-jsbsim-pip',       # rosdep.yaml
    'dask': 'python3-dask-pip',           # rosdep.yaml
    'distributed': 'python3-distributed-pip',   # rosdep.yaml
    'pyarrow': 'python3-pyarrow-pip',     # rosdep.yaml
    'pymavlink': 'python3-pymavlink-pip',  # rosdep.yaml
}
#: the keys of THIRD_PARTY that rosdep.yaml of this repository defines
LOCAL_ROSDEP_KEYS = ('python3-mcap-pip', 'python3-jsbsim-pip', 'python3-dask-pip',
                     'python3-distributed-pip', 'python3-pyarrow-pip', 'python3-pymavlink-pip')

#: ROS packages, imported (and declared) under their own name
ROS_PACKAGES = {
    'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'ament_index_python', 'rosidl_runtime_py',
    'rosbag2_py', 'launch', 'launch_ros',
    'std_msgs', 'nav_msgs', 'sensor_msgs', 'geometry_msgs', 'diagnostic_msgs', 'rosgraph_msgs',
}

#: (package, file in its code) -> the package that imports the modules the file names by string
LOADED_BY = {('autoflight_common', 'registry.py'): 'autoflight_bringup'}

RUN_TAGS = ('depend', 'exec_depend')
TEST_TAGS = RUN_TAGS + ('test_depend',)
ALL_TAGS = TEST_TAGS + ('build_depend', 'build_export_depend', 'buildtool_depend')

MSG_TYPE = re.compile(r'^([a-z][a-z0-9_]*)/(?:msg|srv|action)/[A-Z][A-Za-z0-9]*$')
MODULE_REF = re.compile(r'^([a-z][a-z0-9_]*)(?:\.[a-z_][a-z0-9_]*)+(?::[A-Za-z_]\w*)?$')


def packages(src=SRC):
    return sorted(p.name for p in Path(src).iterdir() if (p / 'package.xml').is_file())


def declared(pkg_dir, tags):
    root = ET.parse(Path(pkg_dir) / 'package.xml').getroot()
    return {e.text.strip() for t in tags for e in root.findall(t)}


def _py_files(d):
    return sorted(Path(d).rglob('*.py')) if Path(d).is_dir() else []


def imported(files):
    """{top-level module: {file names}} of the imports (and message-type strings) in files."""
    out = {}

    def add(name, f):
        out.setdefault(name.split('.')[0], set()).add(f.name)
    for f in files:
        tree = ast.parse(f.read_text(), filename=str(f))
        for n in ast.walk(tree):
            if isinstance(n, ast.Import):
                for a in n.names:
                    add(a.name, f)
            elif isinstance(n, ast.ImportFrom):
                if n.level == 0 and n.module:
                    add(n.module, f)
            elif isinstance(n, ast.Call):
                fn = n.func.attr if isinstance(n.func, ast.Attribute) else getattr(n.func, 'id', '')
                if (fn in ('import_module', 'importorskip', '__import__') and n.args
                        and isinstance(n.args[0], ast.Constant) and isinstance(n.args[0].value, str)):
                    add(n.args[0].value, f)
            elif isinstance(n, ast.Constant) and isinstance(n.value, str):
                m = MSG_TYPE.match(n.value)
                if m:
                    add(m.group(1), f)
    return out


def string_refs(f, project):
    """Packages that the string constants of f name: project modules ('pkg.mod[:Class]') and
    message types ('pkg/msg/Type')."""
    refs = set()
    for n in ast.walk(ast.parse(Path(f).read_text())):
        if isinstance(n, ast.Constant) and isinstance(n.value, str):
            m = MODULE_REF.match(n.value)
            if m and m.group(1) in project:
                refs.add(m.group(1))
            m = MSG_TYPE.match(n.value)
            if m:
                refs.add(m.group(1))
    return refs


def manifest_key(module, project):
    """The package.xml key of an imported top-level module; None for the standard library."""
    if module in sys.stdlib_module_names or module == '__future__':
        return None
    if module in project or module in ROS_PACKAGES:
        return module
    return THIRD_PARTY.get(module, '?')


def required(src=SRC):
    """{(package, 'code'|'test'): {manifest key: {files}}} of every package under src."""
    project = set(packages(src))
    req = {}
    for pkg in sorted(project):
        for part, d in (('code', Path(src) / pkg / pkg), ('test', Path(src) / pkg / 'test')):
            files = _py_files(d)
            local = {f.stem for f in files}             # helper modules next to the tests
            keys = req.setdefault((pkg, part), {})
            for mod, where in imported(files).items():
                if mod == pkg or (part == 'test' and mod in local):
                    continue
                key = manifest_key(mod, project)
                if key is not None:
                    keys.setdefault(key, set()).update(where)
    for (pkg, fname), loader in LOADED_BY.items():
        f = Path(src) / pkg / pkg / fname
        if f.is_file():
            keys = req.setdefault((loader, 'code'), {})
            for ref in string_refs(f, project) - {loader}:
                keys.setdefault(manifest_key(ref, project), set()).add(f'{pkg}/{fname}, by name')
    return req


def missing(src=SRC):
    """['pkg: code|test imports X (files) but package.xml does not declare KEY']"""
    out = []
    for (pkg, part), keys in sorted(required(src).items()):
        have = declared(Path(src) / pkg, RUN_TAGS if part == 'code' else TEST_TAGS)
        tag = 'exec_depend' if part == 'code' else 'test_depend'
        for key, where in sorted(keys.items(), key=lambda kv: str(kv[0])):
            files = ', '.join(sorted(where))
            if key == '?':
                continue
            if key not in have:
                out.append(f'{pkg}: its {part} imports {key} ({files}) but package.xml has no '
                           f'<{tag}>{key}</{tag}>')
    return out


def unknown(src=SRC):
    """Imports of modules that are in none of the tables."""
    project = set(packages(src))
    out = []
    for pkg in packages(src):
        for part, d in (('code', Path(src) / pkg / pkg), ('test', Path(src) / pkg / 'test')):
            files = _py_files(d)
            local = {f.stem for f in files}
            for mod, where in sorted(imported(files).items()):
                if mod != pkg and not (part == 'test' and mod in local) \
                        and manifest_key(mod, project) == '?':
                    out.append(f'{pkg}: its {part} imports {mod!r} ({", ".join(sorted(where))}), '
                               'which is not a package here: add its rosdep key to THIRD_PARTY '
                               '(or the package to ROS_PACKAGES) and declare it')
    return out


def test_every_import_is_declared():
    problems = missing()
    assert not problems, 'undeclared dependencies:\n' + '\n'.join(problems)


def test_every_imported_module_is_known():
    problems = unknown()
    assert not problems, '\n'.join(problems)


def test_every_declared_key_is_known():
    """No typo in a manifest: every key is a project package, a known ROS package or a rosdep
    key of the table."""
    project = set(packages())
    known = project | ROS_PACKAGES | set(THIRD_PARTY.values())
    bad = [f'{pkg}: <{t}>{k}</{t}>' for pkg in packages() for t in ALL_TAGS
           for k in declared(SRC / pkg, (t,)) if k not in known]
    assert not bad, 'unknown keys (not a package here, not in ROS_PACKAGES / THIRD_PARTY):\n' + '\n'.join(bad)


def test_local_rosdep_keys_are_defined():
    import yaml
    with open(ROOT / 'rosdep.yaml') as f:
        defined = yaml.safe_load(f) or {}
    for key in LOCAL_ROSDEP_KEYS:
        assert key in defined, f'rosdep.yaml does not define {key}'
        assert key in THIRD_PARTY.values()


def test_dependency_graph_is_acyclic():
    """colcon orders the packages by every kind of dependency (test ones too): no cycle."""
    project = set(packages())
    deps = {p: declared(SRC / p, ALL_TAGS) & project for p in project}
    state = {}

    def visit(p, path):
        if state.get(p) == 'done':
            return
        assert state.get(p) != 'open', 'dependency cycle: ' + ' -> '.join(path + [p])
        state[p] = 'open'
        for d in sorted(deps[p]):
            visit(d, path + [p])
        state[p] = 'done'
    for p in sorted(project):
        visit(p, [])


@pytest.mark.parametrize('pkg', packages())
def test_package_is_complete_ament_python(pkg):
    """What colcon needs to take a directory for an ament_python package (an invalid maintainer
    e-mail, for one, makes it a plain Python package without a word)."""
    d = SRC / pkg
    root = ET.parse(d / 'package.xml').getroot()
    assert root.findtext('name') == pkg
    assert root.findtext('export/build_type') == 'ament_python'
    for m in root.findall('maintainer'):
        assert re.fullmatch(r'[^@\s]+@[^@\s]+\.[A-Za-z]{2,}', m.get('email', '')), m.get('email')
    assert (d / 'resource' / pkg).is_file()
    assert (d / 'setup.cfg').is_file()
    assert f"package_name = '{pkg}'" in (d / 'setup.py').read_text()
    assert (d / pkg / '__init__.py').is_file()


# ---------------------------------------------------------------------------
# the check itself, on a made-up workspace
# ---------------------------------------------------------------------------

def _package(src, name, code, deps, test=None):
    d = src / name
    (d / name).mkdir(parents=True)
    (d / name / '__init__.py').write_text('')
    (d / name / 'core.py').write_text(code)
    if test is not None:
        (d / 'test').mkdir()
        (d / 'test' / 'test_core.py').write_text(test)
    body = ''.join(f'  <{t}>{k}</{t}>\n' for t, k in deps)
    (d / 'package.xml').write_text(f'<package format="3"><name>{name}</name>\n{body}</package>\n')


def test_the_check_finds_a_missing_declaration(tmp_path):
    _package(tmp_path, 'pkg_a', 'import numpy\n', [('exec_depend', 'python3-numpy')])
    _package(tmp_path, 'pkg_b',
             'import os\nimport rclpy\nfrom pkg_a import core\nfrom . import core as me\n'
             "T = 'sensor_msgs/msg/Imu'\n",
             [('exec_depend', 'pkg_a'), ('exec_depend', 'rclpy'), ('test_depend', 'sensor_msgs')],
             test='import pytest\nimport helper\nimport pkg_b\nfrom plant import x\n')
    (tmp_path / 'pkg_b' / 'test' / 'helper.py').write_text('import scipy\n')
    problems = missing(tmp_path)
    assert any(p.startswith('pkg_b: its code imports sensor_msgs') for p in problems), problems
    assert any(p.startswith('pkg_b: its test imports python3-pytest') for p in problems), problems
    assert any(p.startswith('pkg_b: its test imports python3-scipy') for p in problems), problems
    assert not any(p.startswith('pkg_a') for p in problems), problems
    assert not any(f'imports {k} ' in p for p in problems for k in ('pkg_a', 'rclpy', 'helper', 'os'))
    assert len(problems) == 3, problems
    assert [u.split(' (')[0] for u in unknown(tmp_path)] == ["pkg_b: its test imports 'plant'"]
