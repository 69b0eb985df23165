"""
The package's layers import one way down, and rclpy and MuJoCo each live in one layer.

Every import of every module (lazy ones inside functions included) is read from its syntax
tree, so a layer that reaches up, even in a function body, fails here.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'cpg_gait'
#: Each layer and the layers it may import from (itself included).
ALLOWED = {
    'core': {'core'},
    'robot': {'core', 'robot'},
    'walker': {'core', 'robot', 'walker'},
    'ros': {'core', 'robot', 'walker', 'ros'},
    'cli': {'core', 'robot', 'walker', 'cli'},
}
#: Third-party packages that only one layer may import.
OWNED = {'rclpy': 'ros', 'mujoco': 'walker', 'dm_control': 'walker'}


def _imports(path):
    """Yield (line, absolute module name) for every import in the file at ``path``."""
    layer = path.relative_to(PACKAGE).parts[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ['cpg_gait', layer][:3 - node.level] if node.level <= 2 else []
                module = '.'.join(base + ([node.module] if node.module else []))
                names = ([module + '.' + a.name for a in node.names] if not node.module
                         else [module])
                for name in names:
                    yield node.lineno, name
            else:
                yield node.lineno, node.module


def _modules():
    return sorted(p for p in PACKAGE.rglob('*.py') if len(p.relative_to(PACKAGE).parts) > 1)


def test_every_module_is_in_a_layer():
    assert {p.name for p in PACKAGE.glob('*.py')} == {'__init__.py'}
    assert {p.relative_to(PACKAGE).parts[0] for p in _modules()} == set(ALLOWED)


@pytest.mark.parametrize('path', _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_go_down_the_layers(path):
    layer = path.relative_to(PACKAGE).parts[0]
    wrong = []
    for line, name in _imports(path):
        parts = name.split('.')
        if parts[0] == 'cpg_gait':
            if len(parts) < 2 or parts[1] not in ALLOWED[layer]:
                wrong.append(f'line {line}: {name}')
        elif parts[0] in OWNED and OWNED[parts[0]] != layer:
            wrong.append(f'line {line}: {name} belongs to {OWNED[parts[0]]}')
    assert not wrong, f'{layer} may import {sorted(ALLOWED[layer])} only'


def test_the_check_sees_an_upward_import(tmp_path, monkeypatch):
    # The guard itself can fail: a core module that imports the node is caught.
    fake = tmp_path / 'cpg_gait'
    (fake / 'core').mkdir(parents=True)
    bad = fake / 'core' / 'bad.py'
    bad.write_text('def f():\n    from cpg_gait.ros.node import CpgNode\n    import rclpy\n')
    monkeypatch.setattr(__import__(__name__), 'PACKAGE', fake)
    assert [name for _, name in _imports(bad)] == ['cpg_gait.ros.node', 'rclpy']
    with pytest.raises(AssertionError):
        test_imports_go_down_the_layers(bad)
