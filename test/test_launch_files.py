"""
The launch files, read as syntax (the ``launch`` package is not on PyPI here).

Each file parses, defines ``generate_launch_description``, names only executables of this
package that setup.py installs, passes only parameters those nodes declare (or that every
rclpy node has), and declares every launch argument it reads.
"""

import ast
from pathlib import Path

from cpg_gait.robot.inputs import PARAMETERS
import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch'
FILES = ('cpg_node.launch.py', 'walker_demo.launch.py')
#: Parameters every rclpy node declares.
NODE_PARAMETERS = {'use_sim_time'}
#: Other packages' executables the demo uses, with the parameters they take (their docs).
FOREIGN = {
    ('robot_state_publisher', 'robot_state_publisher'): {
        'robot_description', 'publish_frequency', 'ignore_timestamp', 'frame_prefix',
        'use_sim_time'},
    ('rviz2', 'rviz2'): {'use_sim_time'},
}


def _console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return {item.value.split('=')[0].strip(): item.value.split('=')[1].strip()
                            for item in value.elts}
    raise AssertionError('no console_scripts in setup.py')


def _declared(module_path):
    """Return the names passed to declare_parameter in a node module (its syntax)."""
    names = set()
    for node in ast.walk(ast.parse(module_path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, 'attr', '') == 'declare_parameter' \
                and node.args and isinstance(node.args[0], ast.Constant):
            names.add(node.args[0].value)
    return names


def _declared_by(executable):
    scripts = _console_scripts()
    module = scripts[executable].split(':')[0]
    path = ROOT / (module.replace('.', '/') + '.py')
    names = _declared(path)
    if executable == 'cpg_node':  # declared in a loop from the specs
        names |= {spec.name for spec in PARAMETERS}
    return names | NODE_PARAMETERS


def _keyword(call, name):
    for kw in call.keywords:
        if kw.arg == name:
            return kw.value
    return None


def _calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and (getattr(n.func, 'id', None) == name or getattr(n.func, 'attr', None) == name)]


def _tree(name):
    return ast.parse((LAUNCH / name).read_text(), name)


def test_the_launch_directory_holds_the_two_files():
    assert sorted(p.name for p in LAUNCH.glob('*.launch.py')) == sorted(FILES)


@pytest.mark.parametrize('name', FILES)
def test_defines_generate_launch_description(name):
    tree = _tree(name)
    functions = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert [f.name for f in functions] == ['generate_launch_description']
    assert not functions[0].args.args
    assert ast.get_docstring(tree), 'a launch file says how to use it'


@pytest.mark.parametrize('name', FILES)
def test_nodes_are_installed_executables_with_declared_parameters(name):
    scripts = _console_scripts()
    nodes = _calls(_tree(name), 'Node')
    assert nodes
    for call in nodes:
        package = _keyword(call, 'package').value
        executable = _keyword(call, 'executable').value
        if package == 'cpg_gait':
            assert executable in scripts, f'{executable} is not a console script of setup.py'
            allowed = _declared_by(executable)
        else:
            assert (package, executable) in FOREIGN, (package, executable)
            allowed = FOREIGN[(package, executable)]
        parameters = _keyword(call, 'parameters')
        for item in (parameters.elts if parameters is not None else []):
            if isinstance(item, ast.Dict):
                keys = {k.value for k in item.keys}
                assert keys <= allowed, f'{executable}: undeclared {sorted(keys - allowed)}'


@pytest.mark.parametrize('name', FILES)
def test_every_launch_argument_read_is_declared(name):
    tree = _tree(name)
    declared = {c.args[0].value for c in _calls(tree, 'DeclareLaunchArgument')}
    read = {c.args[0].value for c in _calls(tree, 'LaunchConfiguration')}
    assert read <= declared, sorted(read - declared)
    assert declared <= read, f'declared but unused: {sorted(declared - read)}'


def test_cpg_node_launch_takes_params_file_robot_file_and_namespace():
    tree = _tree('cpg_node.launch.py')
    declared = {c.args[0].value for c in _calls(tree, 'DeclareLaunchArgument')}
    assert declared == {'params_file', 'robot_file', 'namespace'}
    (node,) = _calls(tree, 'Node')
    assert _keyword(node, 'namespace').args[0].value == 'namespace'


def test_walker_demo_runs_the_loop_on_sim_time_with_rviz_optional():
    tree = _tree('walker_demo.launch.py')
    nodes = {_keyword(c, 'executable').value: c for c in _calls(tree, 'Node')}
    assert set(nodes) == {'walker_sim', 'cpg_node', 'robot_state_publisher', 'rviz2'}
    for executable in ('cpg_node', 'robot_state_publisher'):
        (params,) = _keyword(nodes[executable], 'parameters').elts
        values = dict(zip((k.value for k in params.keys), params.values))
        assert values['use_sim_time'].value is True
    rviz = nodes['rviz2']
    condition = _keyword(rviz, 'condition')
    assert condition.func.id == 'IfCondition'
    assert condition.args[0].args[0].value == 'rviz'
    # the files it reads are in the package (installed to share/cpg_gait/config)
    text = (LAUNCH / 'walker_demo.launch.py').read_text()
    for relative in ("'config', 'urdf', 'walker.urdf'", "'config', 'walker.rviz'",
                     "'config', 'hip_knee_walk.yaml'"):
        assert relative in text
    assert (ROOT / 'config' / 'urdf' / 'walker.urdf').is_file()
    assert (ROOT / 'config' / 'walker.rviz').is_file()
    # ~/walk is the cpg_node service the demo calls
    assert "'/cpg_node/walk', 'std_srvs/srv/SetBool'" in text


def test_the_rviz_config_shows_the_robot_from_the_latched_description():
    import yaml
    config = yaml.safe_load((ROOT / 'config' / 'walker.rviz').read_text())
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'odom'
    model = next(d for d in manager['Displays']
                 if d['Class'] == 'rviz_default_plugins/RobotModel')
    assert model['Description Topic']['Value'] == '/robot_description'
    assert model['Description Topic']['Durability Policy'] == 'Transient Local'
