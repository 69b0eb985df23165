"""Build the package with colcon and check the layout ``ros2 run`` relies on."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.colcon

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'cpg_gait'
EXECUTABLES = ('cpg_node', 'cpg_sim', 'walker_sim', 'cpg_demo')

# Top-level entries of the source tree colcon must not see (the venv, earlier builds).
TOP_LEVEL_IGNORE = {'.venv', 'build', 'install', 'log', '.git', '.pytest_cache',
                    '.hypothesis'}


def _colcon():
    # colcon must come from the same environment as rclpy, or the built
    # executables cannot import the ROS message packages.
    candidate = Path(sys.executable).parent / 'colcon'
    if candidate.exists():
        return str(candidate)
    found = shutil.which('colcon')
    if found is None:
        pytest.fail('colcon not found next to %s nor on PATH' % sys.executable)
    return found


def _ignore(directory, names):
    ignored = {n for n in names if n == '__pycache__' or n.endswith('.egg-info')}
    if Path(directory).resolve() == PACKAGE_ROOT:
        ignored |= TOP_LEVEL_IGNORE & set(names)
    return ignored


def _run(cmd, env, cwd, timeout=300):
    proc = subprocess.run(
        cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, timeout=timeout)
    return proc.returncode, proc.stdout


def _run_sourced(install_base, command, env, cwd):
    # What a user gets after `. install/setup.sh`.
    script = '. "$1/setup.sh" && shift && exec "$@"'
    return _run(['sh', '-c', script, 'sh', str(install_base)] + command, env, cwd)


@pytest.fixture(scope='module', params=[False, True], ids=['copy', 'symlink'])
def workspace(request, tmp_path_factory):
    """Build a copy of the package source with colcon; yield the paths."""
    symlink = request.param
    tmp = tmp_path_factory.mktemp('colcon_symlink' if symlink else 'colcon')
    src = tmp / 'src' / PACKAGE
    shutil.copytree(PACKAGE_ROOT, src, ignore=_ignore, symlinks=True)
    env = dict(os.environ)  # whole: the ROS wheels need LD_LIBRARY_PATH & co
    env['COLCON_HOME'] = str(tmp / 'colcon_home')  # no user defaults.yaml
    env.pop('COLCON_DEFAULTS_FILE', None)
    cmd = [_colcon(), '--log-base', str(tmp / 'log'), 'build',
           '--base-paths', str(tmp / 'src'),
           '--build-base', str(tmp / 'build'),
           '--install-base', str(tmp / 'install'),
           '--packages-select', PACKAGE,
           '--event-handlers', 'console_direct+']
    if symlink:
        cmd.append('--symlink-install')
    rc, out = _run(cmd, env, tmp)
    assert rc == 0, 'colcon build failed (rc=%d):\n%s' % (rc, out)
    yield {'tmp': tmp, 'install': tmp / 'install', 'env': env}


def test_executables_installed_where_ros2_run_looks(workspace):
    lib = workspace['install'] / PACKAGE / 'lib' / PACKAGE
    for name in EXECUTABLES:
        exe = lib / name
        assert exe.is_file(), '%s missing; lib/%s has %s' % (
            exe, PACKAGE, sorted(p.name for p in lib.iterdir()) if lib.is_dir() else None)
        assert os.access(exe, os.X_OK), '%s is not executable' % exe


def test_share_files_installed(workspace):
    prefix = workspace['install'] / PACKAGE
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
    assert marker.is_file(), marker
    assert (prefix / 'share' / PACKAGE / 'package.xml').is_file()
    yamls = sorted((prefix / 'share' / PACKAGE / 'config').glob('*.yaml'))
    assert yamls, 'no config/*.yaml installed under share/%s/config' % PACKAGE
    expected = sorted(p.name for p in (PACKAGE_ROOT / 'config').glob('*.yaml'))
    assert [p.name for p in yamls] == expected
    robots = sorted((prefix / 'share' / PACKAGE / 'config' / 'robots').glob('*.yaml'))
    expected = sorted(p.name for p in (PACKAGE_ROOT / 'config' / 'robots').glob('*.yaml'))
    assert expected and [p.name for p in robots] == expected


def test_launch_files_urdf_rviz_and_controllers_installed(workspace):
    share = workspace['install'] / PACKAGE / 'share' / PACKAGE
    for pattern in ('launch/*.launch.py', 'config/urdf/*.urdf', 'config/*.rviz',
                    'config/controllers/*.yaml'):
        installed = sorted(p.name for p in share.glob(pattern))
        expected = sorted(p.name for p in PACKAGE_ROOT.glob(pattern))
        assert expected and installed == expected, (pattern, installed)
    for name in ('cpg_node.launch.py', 'walker_demo.launch.py'):
        # what `ros2 launch cpg_gait <name>` opens: the same file
        installed = share / 'launch' / name
        assert installed.read_text() == (PACKAGE_ROOT / 'launch' / name).read_text()


def test_cpg_sim_help_with_setup_sh(workspace):
    exe = workspace['install'] / PACKAGE / 'lib' / PACKAGE / 'cpg_sim'
    rc, out = _run_sourced(workspace['install'], [str(exe), '--help'],
                           workspace['env'], workspace['tmp'])
    assert rc == 0, 'cpg_sim --help failed (rc=%d):\n%s' % (rc, out)


def test_cpg_sim_help_with_plain_environment(workspace):
    """The installed tree alone is enough: PYTHONPATH and AMENT_PREFIX_PATH."""
    prefix = workspace['install'] / PACKAGE
    site = sorted(prefix.glob('lib/python3*/site-packages'))
    assert len(site) == 1, site
    env = dict(workspace['env'])
    paths = [str(site[0])]
    if (workspace['tmp'] / 'build' / PACKAGE / PACKAGE).is_symlink():
        # --symlink-install: the package is imported from the build directory.
        paths.insert(0, str(workspace['tmp'] / 'build' / PACKAGE))
    env['PYTHONPATH'] = os.pathsep.join(
        paths + [p for p in [env.get('PYTHONPATH')] if p])
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(
        [str(prefix)] + [p for p in [env.get('AMENT_PREFIX_PATH')] if p])
    rc, out = _run([str(prefix / 'lib' / PACKAGE / 'cpg_sim'), '--help'],
                   env, workspace['tmp'])
    assert rc == 0, 'cpg_sim --help failed (rc=%d):\n%s' % (rc, out)


def test_ament_index_finds_installed_share(workspace):
    code = ('from ament_index_python.packages import get_package_share_directory\n'
            'print(get_package_share_directory(%r))' % PACKAGE)
    rc, out = _run_sourced(workspace['install'], [sys.executable, '-c', code],
                           workspace['env'], workspace['tmp'])
    assert rc == 0, out
    share = Path(out.strip().splitlines()[-1])
    assert share.resolve() == (workspace['install'] / PACKAGE / 'share' / PACKAGE).resolve()
